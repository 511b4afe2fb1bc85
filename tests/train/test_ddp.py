"""DistributedDataParallel with 2 gloo processes follows the same loss curve as 1 process.

The IMU-only model is used because it has no BatchNorm: with BatchNorm, per-process batch
statistics legitimately differ from full-batch ones (standard DDP behaviour).
"""

import json

import pytest
import torch
import torch.distributed as dist
import torch.multiprocessing as mp

from admbench.config import load_sections
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL

CFG = SMALL + ["model.sensors=[imu]", "train.epochs=2", "train.batch_size=4", "loss.lambda_bal=0.0"]


def _worker(rank, world, init_file, store, run_dir, out_file):
    dist.init_process_group("gloo", init_method=f"file://{init_file}", rank=rank, world_size=world)
    torch.set_num_threads(1)
    try:
        res = run_training(load_sections("tiny", CFG), TrainingRequest(run_dir, stores=[store], val_sequences=[],
                                                                     progress=False))
        if rank == 0:
            with open(out_file, "w") as fh:
                json.dump([r["loss"] for r in res.history], fh)
    finally:
        dist.destroy_process_group()


@pytest.mark.slow
def test_two_gloo_processes_match_one_process(tmp_path):
    store = make_fake_store(tmp_path / "s.zarr", frames=24)
    single = run_training(load_sections("tiny", CFG),
                          TrainingRequest(tmp_path / "one", stores=[store], val_sequences=[], progress=False))
    out = tmp_path / "ddp.json"
    mp.spawn(_worker, args=(2, str(tmp_path / "init"), store, tmp_path / "two", out), nprocs=2, join=True)
    ddp = json.loads(out.read_text())
    one = [r["loss"] for r in single.history]
    assert len(ddp) == len(one) == 2
    assert ddp == pytest.approx(one, rel=1e-5)
    a = torch.load(tmp_path / "one" / "checkpoints" / "epoch_0002.pt", weights_only=True)["model"]
    b = torch.load(tmp_path / "two" / "checkpoints" / "epoch_0002.pt", weights_only=True)["model"]
    diffs = {k: float(_comparable(k, a[k] - b[k]).abs().max()) for k in a}
    assert max(diffs.values()) < 1e-4, sorted(diffs.items(), key=lambda kv: -kv[1])[:5]


def _comparable(name, delta):
    """Attention key biases get an exactly-zero true gradient (softmax is shift invariant), so AdamW turns
    round-off noise into lr-sized steps there; they are left out of the weight comparison."""
    if name.endswith("in_proj_bias"):
        d = delta.shape[0] // 3
        return torch.cat([delta[:d], delta[2 * d:]])
    return delta
