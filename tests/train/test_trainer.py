"""Training: exact resume, NaN stop, fine-tuning across sensor sets, safe checkpoints, DDP = 1 process."""

import json
import pickle
from pathlib import Path

import pytest
import torch

from admbench.checkpoints.files import load_checkpoint
from admbench.cli.main import main
from admbench.config import load_sections
from admbench.errors import AdmbenchError
from admbench.models.build import model_from_config
from admbench.predict.model import load_model
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training
from admbench.train.trainer import TrainJob, train
from admbench.windows.from_config import make_dataset
from tests.train.fake_store import make_fake_store

SMALL = ["model.d_model=16", "model.expert_hidden=16", "model.ffn_hidden=16", "model.head_hidden=16",
         "model.router_hidden=16", "model.imu_hidden=16", "model.lidar_channels=[4,8,8]",
         "model.lidar_motion_channels=[8,8]", "train.window=4", "train.stride=2"]


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("s") / "fake.zarr", frames=24)


def small_cfg(*extra):
    return load_sections("tiny", SMALL + list(extra))


def test_resume_is_exact(store, tmp_path):
    full = run_training(small_cfg("train.epochs=2"), TrainingRequest(tmp_path / "full", stores=[store], progress=False))
    run_training(small_cfg("train.epochs=1"), TrainingRequest(tmp_path / "split", stores=[store], progress=False))
    # resume continues with the run's own config, told to go on to epoch 2
    ckpt_cfg = load_checkpoint(tmp_path / "split")["config"]
    assert ckpt_cfg["train"]["epochs"] == 1
    # the checkpointed config wins over the one passed
    resumed = run_training(small_cfg("train.lr=0.5"), TrainingRequest(tmp_path / "split", stores=[store], resume=True,
                                                                      epochs=2, progress=False))
    a = load_checkpoint(full.last_checkpoint)["model"]
    b = load_checkpoint(resumed.last_checkpoint)["model"]
    assert a.keys() == b.keys()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert [r["loss"] for r in full.history] == [r["loss"] for r in resumed.history]
    lines = (tmp_path / "split" / "metrics.jsonl").read_text().splitlines()
    assert [json.loads(line)["epoch"] for line in lines] == [1, 2]
    assert "val/t_rel_percent" in full.history[-1] and "val/ate_raw_m" in full.history[-1]


class _NaNAfter(torch.nn.Module):
    def __init__(self, inner, after):
        super().__init__()
        self.inner, self.after, self.calls = inner, after, 0

    def forward(self, out, target):
        self.calls += 1
        losses = self.inner(out, target)
        if self.calls > self.after:
            losses["total"] = losses["total"] * float("nan")
        return losses


def test_nan_loss_stops_with_message_and_keeps_last_good_checkpoint(store, tmp_path):
    cfg = small_cfg("train.epochs=3")
    data = make_dataset(cfg, [store], None, augment=False)
    model, loss = model_from_config(cfg)
    steps_per_epoch = len(data) // cfg.train.batch_size
    with pytest.raises(AdmbenchError, match=r"loss is nan at epoch 2.*last good checkpoint: .*epoch_0001\.pt"):
        train(cfg, TrainJob(tmp_path / "run", model=model, loss_fn=_NaNAfter(loss, steps_per_epoch + 1),
                            train_set=data, progress=False))
    assert load_checkpoint(tmp_path / "run")["epoch"] == 1


def test_init_from_other_sensor_set_reports_loaded_weights(store, tmp_path):
    cfg = small_cfg("model.sensors=[imu]", "train.epochs=1")
    src = run_training(cfg, TrainingRequest(tmp_path / "imu", stores=[store], progress=False))
    cfg2 = small_cfg("model.sensors=LIO", "train.epochs=1")
    run_training(cfg2, TrainingRequest(tmp_path / "lio", stores=[store], init_from=src.last_checkpoint, progress=False))
    report = json.loads((tmp_path / "lio" / "init_from.json").read_text())
    assert any(n.startswith("encoders.imu.") for n in report["loaded"])
    assert any(n.startswith("encoders.lidar.") for n in report["not_in_checkpoint"])
    # per-sensor experts follow the sensor, not the position: imu is expert 0 there, expert 1 in LIO
    key = "branch_translation.asmoe.experts.{}.mlp.0.weight"
    src = load_checkpoint(src.last_checkpoint)["model"]
    from admbench.train.trainer import init_from_checkpoint

    model, _ = model_from_config(cfg2)
    init_from_checkpoint(model, tmp_path / "imu")
    assert torch.equal(model.state_dict()[key.format(1)], src[key.format(0)])
    assert not torch.equal(model.state_dict()[key.format(0)], src[key.format(0)])
    assert key.format(0) in report["not_in_checkpoint"]


def test_checkpoint_of_incompatible_config_is_refused(store, tmp_path):
    cfg = small_cfg("model.sensors=[imu]", "train.epochs=1")
    res = run_training(cfg, TrainingRequest(tmp_path / "r", stores=[store], progress=False))
    payload = torch.load(res.last_checkpoint, weights_only=True)
    payload["config_yaml"] = payload["config_yaml"].replace("d_model: 16", "d_model: 24")
    torch.save(payload, tmp_path / "bad.pt")
    with pytest.raises(AdmbenchError, match="do not fit"):
        load_model(tmp_path / "bad.pt")


class _Evil:
    def __reduce__(self):
        import os

        return (os.system, ("touch /tmp/admbench_pwned",))


@pytest.mark.filterwarnings("ignore:Detected pickle protocol")
def test_checkpoints_never_unpickle_arbitrary_objects(tmp_path):
    evil = tmp_path / "evil.pt"
    torch.save({"format": 1, "model": _Evil()}, evil)
    with pytest.raises(AdmbenchError, match="refused"):
        load_checkpoint(evil)
    assert not Path("/tmp/admbench_pwned").exists()
    (tmp_path / "junk.pt").write_bytes(pickle.dumps([1, 2]) + b"garbage")
    with pytest.raises(AdmbenchError):
        load_checkpoint(tmp_path / "junk.pt")


def test_cli_train_and_predict_write_run_folder_and_trajectories(store, tmp_path):
    args = ["train", "tiny", "--store", str(store), "--out", str(tmp_path / "run"), "--epochs", "1", "--quiet"]
    for s in SMALL:
        args += ["--set", s]
    assert main(args) == 0
    run = tmp_path / "run"
    assert (run / "config.yaml").is_file() and (run / "checkpoints" / "latest").is_file()
    assert main(["predict", str(run), str(store), "-o", str(tmp_path / "pred")]) == 0
    from admbench.eval.trajectory_io import read_kitti

    assert len(read_kitti(tmp_path / "pred" / "trajectories" / "c.txt")) == 24
    assert (tmp_path / "pred" / "router_weights" / "c.parquet").is_file()
    assert main(["eval", str(tmp_path / "pred" / "trajectories"), "--gt", str(tmp_path / "pred" / "ground_truth"),
                 "--json", str(tmp_path / "res.json")]) == 0
    assert json.loads((tmp_path / "res.json").read_text())["sequences"]["c"]["n_poses"] == 24


def test_cli_reports_sensor_the_store_lacks(store, tmp_path, capsys):
    code = main(["train", "tiny", "--store", str(store), "--out", str(tmp_path / "r"), "--set", "model.sensors=VIO"])
    assert code == 2
    assert "no 'rgb' array" in capsys.readouterr().err
