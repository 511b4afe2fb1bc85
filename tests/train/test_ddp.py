"""DistributedDataParallel with 2 gloo processes follows the same loss curve as 1 process.

The IMU-only model is used because it has no BatchNorm: with BatchNorm, per-process batch
statistics legitimately differ from full-batch ones (standard DDP behaviour).
"""

import json

import numpy as np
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
    from admbench.models import losses

    built = []
    original = losses.ADMFusionLoss.__init__

    def recording_init(self, *args, **kwargs):   # keep this process's loss module to read its weights after
        original(self, *args, **kwargs)
        built.append(self)

    losses.ADMFusionLoss.__init__ = recording_init
    dist.init_process_group("gloo", init_method=f"file://{init_file}", rank=rank, world_size=world)
    torch.set_num_threads(1)
    try:
        res = run_training(load_sections("tiny", CFG), TrainingRequest(run_dir, stores=[store], val_sequences=[],
                                                                     progress=False))
        if rank == 0:
            with open(out_file, "w") as fh:
                json.dump([r["loss"] for r in res.history], fh)
        dist.barrier()
        # each process's own loss weights (s_t, s_r): the checkpoint holds rank 0's, every rank must agree
        mine = {k: v.tolist() for k, v in built[-1].state_dict().items()}
        gathered = [None] * world
        dist.all_gather_object(gathered, mine)
        if rank == 0:
            with open(str(out_file) + ".loss", "w") as fh:
                json.dump(gathered, fh)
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
    # the loss's learned weights (s_t, s_r, outside DDP's model) are the same on both processes, and the 1-process
    # run's (their gradients are averaged over the processes as the model's are)
    ranks = json.loads((tmp_path / "ddp.json.loss").read_text())
    assert ranks[0] == ranks[1]
    single_loss = torch.load(tmp_path / "one" / "checkpoints" / "epoch_0002.pt", weights_only=False)["extra"]["loss"]
    for k, v in single_loss.items():
        assert np.asarray(ranks[0][k], dtype=float) == pytest.approx(v.double().numpy(), abs=1e-6), k


def _comparable(name, delta):
    """Attention key biases get an exactly-zero true gradient (softmax is shift invariant), so AdamW turns
    round-off noise into lr-sized steps there; they are left out of the weight comparison."""
    if name.endswith("in_proj_bias"):
        d = delta.shape[0] // 3
        return torch.cat([delta[:d], delta[2 * d:]])
    return delta
