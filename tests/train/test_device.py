"""Every tensor the model sees is on the model's device: training, validation, prediction, streaming.

There is no GPU here, so the model is told to live on the ``meta`` device: a model that records the
devices of its inputs (and refuses any that differ from its parameters') is driven through training with
validation and through `run_prediction`. A path that forgets the device hands it CPU tensors and fails.
"""

import pytest
import torch

from admbench.config import load_sections
from admbench.predict import run as predict_module
from admbench.predict.run import run_prediction
from admbench.train import run as run_module
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL


def _tensors(obj):
    if isinstance(obj, torch.Tensor):
        yield obj
    elif isinstance(obj, dict):
        for v in obj.values():
            yield from _tensors(v)


class DeviceRecorder(torch.nn.Module):
    """Records its inputs' devices; `probe` follows `.to(device)`, the output weights stay computable on CPU."""

    sensors = ["lidar", "imu"]

    def __init__(self):
        super().__init__()
        self.probe = torch.nn.Parameter(torch.zeros(1))  # first parameter: where the model "lives"
        self.bias = torch.nn.Parameter(torch.tensor([0.5, 0.0, 0.0]))
        self.seen: list[tuple[str, ...]] = []

    def to(self, device, *args, **kwargs):
        self.probe = torch.nn.Parameter(torch.zeros(1, device=device))
        return self

    def forward(self, batch):
        devices = tuple(sorted({str(t.device) for t in _tensors(batch)}))
        self.seen.append(devices)
        assert devices == (str(self.probe.device),), f"inputs on {devices}, model on {self.probe.device}"
        b, t = batch["imu"].shape[:2]
        w = torch.full((b, t, 2), 0.5)
        return {"translation": self.bias.expand(b, t, 3), "euler": self.bias.expand(b, t, 3) * 0.0,
                "weights": {"translation": w, "rotation": w}, "sensors": self.sensors}


class RecordingLoss(torch.nn.Module):
    def __init__(self, model):
        super().__init__()
        self.model_ref, self.targets = [model], []  # a list: not a submodule, its parameters are the model's

    def to(self, device, *args, **kwargs):
        return self

    def forward(self, out, target):
        self.targets.append(str(target.device))
        probe = self.model_ref[0].probe
        assert target.device == probe.device, (target.device, probe.device)
        total = ((out["translation"] - 1.0) ** 2).mean()
        return {"total": total, "pose": total.detach()}


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("s") / "fake.zarr", frames=24)


def test_training_validation_and_prediction_feed_the_model_on_its_device(store, tmp_path, monkeypatch):
    model = DeviceRecorder()
    loss = RecordingLoss(model)
    monkeypatch.setattr(run_module, "model_from_config", lambda cfg: (model, loss))
    cfg = load_sections("tiny", SMALL + ["train.epochs=1", "train.device=meta"])
    result = run_training(cfg, TrainingRequest(tmp_path / "run", stores=[store], progress=False))
    assert "val/ate_raw_m" in result.history[-1]  # validation ran
    n_train_batches = len(loss.targets)
    assert n_train_batches > 0 and set(loss.targets) == {"meta"}
    assert len(model.seen) > n_train_batches  # training batches and then validation windows
    assert set(model.seen) == {("meta",)}

    model.seen.clear()
    monkeypatch.setattr(predict_module, "load_model", lambda ckpt: (model, cfg, {"config": cfg.to_dict()}))
    run_prediction(tmp_path / "run", [store], tmp_path / "pred", plots=False, device="meta")
    assert model.seen and set(model.seen) == {("meta",)}


def test_training_runs_where_the_caller_resolved_the_device_and_resolves_none_itself(store, tmp_path, monkeypatch):
    """The command line parses the config and resolves the device once; training takes both as given."""
    from admbench.train import trainer

    def refuse(*args, **kwargs):
        raise AssertionError("the device was resolved a second time")

    model = DeviceRecorder()
    loss = RecordingLoss(model)
    monkeypatch.setattr(run_module, "model_from_config", lambda cfg: (model, loss))
    monkeypatch.setattr(run_module, "resolve_device", refuse)
    monkeypatch.setattr(trainer, "resolve_device", refuse)
    cfg = load_sections("tiny", SMALL + ["train.epochs=1"])
    run_training(cfg, TrainingRequest(tmp_path / "run", stores=[store], val_sequences=[], progress=False,
                                      resolved_device=torch.device("meta")))
    assert loss.targets and set(loss.targets) == {"meta"}


def test_streaming_inference_moves_frames_to_the_model(store):
    from admbench.models.build import model_from_config
    from admbench.models.streaming import StreamingADMFusion

    model, _ = model_from_config(load_sections("tiny", SMALL))
    model.eval().to("meta")
    stream = StreamingADMFusion(model, window=3)
    for _ in range(3):
        frame = {"lidar": torch.zeros(1, 6, 8, 32), "imu": torch.zeros(1, 16, 6), "gyro_rotation": torch.eye(3)[None],
                 "scan_translation": torch.zeros(1, 3), "valid": {"imu": torch.ones(1, dtype=torch.bool)}}
        out = stream.push(frame)
    assert out["translation"].device.type == "meta" and out["translation"].shape == (1, 2, 3)
