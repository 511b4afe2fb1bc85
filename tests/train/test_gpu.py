"""On a CUDA machine: training with validation and prediction on the GPU, mixed precision, the mamba-ssm kernel.

Marked `gpu` and skipped without CUDA (the only tests allowed to skip); `benchmarks/gpu_check.sh` runs them.
"""

import math

import pytest
import torch

from admbench.checkpoints.files import load_checkpoint
from admbench.config import load_sections
from admbench.models.temporal import FUSED, PURE, MambaTemporal, fused_kernel_available
from admbench.predict.run import run_prediction
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL

pytestmark = [pytest.mark.gpu, pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")]


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("s") / "fake.zarr", frames=24)


@pytest.mark.parametrize("precision", ["fp32", "bf16", "fp16"])
def test_train_validate_and_predict_on_cuda(store, tmp_path, precision):
    cfg = load_sections("tiny", SMALL + ["train.epochs=2", "train.device=cuda", f"train.precision={precision}"])
    res = run_training(cfg, TrainingRequest(tmp_path / "run", stores=[store], progress=False))
    assert all(math.isfinite(r["loss"]) for r in res.history)
    assert math.isfinite(res.history[-1]["val/ate_raw_m"])  # validation ran on the GPU model
    preds = run_prediction(tmp_path / "run", [store], tmp_path / "pred", plots=False, device="cuda")
    assert preds and all(torch.isfinite(torch.from_numpy(p.poses)).all() for p in preds)
    assert load_checkpoint(res.last_checkpoint)["model"]["missing"].device.type == "cpu"  # loads anywhere


def test_cuda_resume_continues_the_same_curve(store, tmp_path):
    """On a GPU, cuDNN / atomics make bitwise equality unrealistic; the resumed losses match closely."""
    cfg = load_sections("tiny", SMALL + ["train.epochs=2", "train.device=cuda", "train.schedule=step",
                                       "train.step_epochs=1", "model.sensors=[imu]"])
    full = run_training(cfg, TrainingRequest(tmp_path / "full", stores=[store], val_sequences=[], progress=False))
    one = cfg.with_values({"train.epochs": 1})
    run_training(one, TrainingRequest(tmp_path / "cut", stores=[store], val_sequences=[], progress=False))
    resumed = run_training(cfg, TrainingRequest(tmp_path / "cut", stores=[store], val_sequences=[], progress=False,
                                                resume=True, epochs=2))
    assert [r["loss"] for r in resumed.history] == pytest.approx([r["loss"] for r in full.history], rel=1e-3)


@pytest.mark.skipif(not fused_kernel_available(), reason="mamba-ssm is not installed")
@pytest.mark.parametrize("dtype", [torch.float32, torch.bfloat16])
def test_mamba_ssm_kernel_matches_the_pure_pytorch_scan(dtype):
    torch.manual_seed(0)
    fused = MambaTemporal(64, layers=2, d_state=16, expand=2, fused="auto").cuda()
    pure = MambaTemporal(64, layers=2, d_state=16, expand=2, fused="off").cuda()
    pure.load_state_dict(fused.state_dict())
    x = torch.randn(4, 10, 64, device="cuda", requires_grad=True)
    with torch.autocast("cuda", dtype=dtype, enabled=dtype != torch.float32):
        a = fused(x)
        b = pure(x)
    assert fused.last_path == FUSED and pure.last_path == PURE
    tol = 1e-4 if dtype == torch.float32 else 3e-2
    torch.testing.assert_close(a.float(), b.float(), atol=tol, rtol=tol)
    ga, = torch.autograd.grad(a.float().sum(), x)
    gb, = torch.autograd.grad(b.float().sum(), x)
    torch.testing.assert_close(ga, gb, atol=10 * tol, rtol=10 * tol)
