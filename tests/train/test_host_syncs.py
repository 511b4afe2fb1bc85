"""Training reads device numbers on the host once per logging interval, not once per step, and logs the same sums.

On a GPU each `float(t)`, `t.item()`, `bool(t)` or `t.tolist()` of a device tensor waits for every queued
kernel; one per step keeps the GPU idle between steps. These tests count such reads on a CPU run, where the
calls are the same ones a GPU run would make.
"""

import collections
import math
import traceback
from pathlib import Path

import pytest
import torch

from admbench.config import load_sections
from admbench.errors import AdmbenchError
from admbench.models.build import model_from_config
from admbench.train import trainer
from admbench.train.step_tally import StepTally
from admbench.windows.from_config import make_dataset
from tests.train.fake_store import make_fake_store

SMALL = ["model.d_model=16", "model.expert_hidden=16", "model.ffn_hidden=16", "model.head_hidden=16",
         "model.router_hidden=16", "model.imu_hidden=16", "model.lidar_channels=[4,8,8]",
         "model.lidar_motion_channels=[8,8]", "train.window=4", "train.stride=1", "model.sensors=LIO"]
READS = ("item", "__float__", "__bool__", "__int__", "tolist")


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("s") / "fake.zarr", {"a": "train", "b": "train"}, frames=24)


def _setup(store):
    cfg = load_sections("tiny", SMALL + ["train.epochs=1"])
    data = make_dataset(cfg, [store], None, augment=False)
    model, loss = model_from_config(cfg)
    return cfg, data, model, loss


@pytest.fixture
def host_reads(monkeypatch):
    """Counter of tensor->host reads, by caller. The optimisers' own `.item()` on their step counters is left
    out: with `capturable=False` those counters are host tensors on every device, so they never wait for a GPU."""
    calls = collections.Counter()

    def counting(name, original):
        def read(self, *args, **kwargs):
            caller = traceback.extract_stack(limit=2)[0]
            if "torch/optim/" not in Path(caller.filename).as_posix():
                calls[(name, Path(caller.filename).name, caller.lineno)] += 1
            return original(self, *args, **kwargs)
        return read

    for name in READS:
        monkeypatch.setattr(torch.Tensor, name, counting(name, getattr(torch.Tensor, name)))
    return calls


def test_a_training_epoch_reads_the_device_once_per_logging_interval(store, tmp_path, monkeypatch, host_reads):
    """Per step nothing is read; per interval one read (losses for the finiteness check and the progress bar);
    per epoch one read per logged mean, plus the loader's seed and the sampler's order (host tensors)."""
    cfg, data, model, loss = _setup(store)
    monkeypatch.setattr(trainer, "LOG_EVERY", 4)
    res = trainer.train(cfg, trainer.TrainJob(tmp_path / "run", model=model, loss_fn=loss, train_set=data,
                                              progress=True))
    steps = res.history[-1]["step"]
    logged = [k for k in res.history[-1] if k == "loss" or k.startswith(("loss/", "router/"))]
    reads = sum(host_reads.values())
    assert steps >= 8 and any(k.startswith("router/") for k in logged)
    assert reads <= steps // 4 + 1 + len(logged) + 4, host_reads
    assert reads < steps + len(logged), host_reads   # the loop before this made ~11 reads per step


class _NaNFrom(torch.nn.Module):
    def __init__(self, inner, step):
        super().__init__()
        self.inner, self.step, self.calls = inner, step, 0

    def forward(self, out, target):
        losses = self.inner(out, target)
        self.calls += 1
        if self.calls > self.step:
            losses["total"] = losses["total"] * float("nan")
        return losses


def test_a_non_finite_loss_inside_an_interval_names_its_step_and_saves_nothing(store, tmp_path, monkeypatch):
    """The loss is checked at the interval's read, and the step named is the first non-finite one in it."""
    cfg, data, model, loss = _setup(store)
    monkeypatch.setattr(trainer, "LOG_EVERY", 1000)
    with pytest.raises(AdmbenchError, match=r"^loss is nan at epoch 1, step 3: training stopped$"):
        trainer.train(cfg, trainer.TrainJob(tmp_path / "run", model=model, loss_fn=_NaNFrom(loss, 3), train_set=data,
                                            progress=False))
    assert not list((tmp_path / "run" / "checkpoints").glob("*.pt"))


def test_sums_on_the_device_equal_the_host_sums_bit_for_bit():
    """float64 device sums of float32 terms are the sums of their Python floats; router sums keep their dtype."""
    gen = torch.Generator().manual_seed(0)
    tally, host, host_router = StepTally(3, ["a", "b"]), 0.0, 0.0
    for step in range(50):
        value = torch.rand((), generator=gen, dtype=torch.float32) * 10 ** float(step % 7 - 3)
        w = torch.softmax(torch.randn(2, 5, 2, generator=gen), dim=-1)
        tally.add(step, {"total": value}, {"weights": {"translation": w}})
        host += float(value)
        host_router = host_router + w.reshape(-1, 2).mean(dim=0)[0]
        if tally.due():
            shown, bad = tally.read()
            assert shown == float(value) and bad is None
    terms, router = tally.means(50)
    assert terms["total"] == host / 50 and math.isfinite(terms["total"])
    assert router["router/translation/a"] == float(host_router) / 50
