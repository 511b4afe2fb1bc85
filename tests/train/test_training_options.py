"""Training options: precision, lr schedules and exact resume, best checkpoint + pruning, TensorBoard,
the typed `train:` section and optimiser, recorded input shapes, devices on the command line."""

import json
import math

import numpy as np
import pytest
import torch
import yaml

from admbench.checkpoints.files import load_checkpoint
from admbench.cli.main import main
from admbench.config import Sections, load_config, load_sections
from admbench.errors import AdmbenchError, ConfigError
from admbench.models.build import model_from_config
from admbench.predict.run import run_prediction
from admbench.train.config import TrainConfig
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training
from admbench.train.schedule import lr_factor
from admbench.train.trainer import TrainJob, train
from admbench.windows.from_config import make_dataset
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("s") / "fake.zarr", frames=24)


def small_cfg(*extra):
    """IMU-only (fast) unless told otherwise; no TensorBoard unless told otherwise."""
    return load_sections("tiny", SMALL + ["train.logger=none", "model.sensors=[imu]"] + list(extra))


def _train_losses(store, tmp_path, precision):
    cfg = small_cfg("train.epochs=1", f"train.precision={precision}", "model.sensors=LIO")
    data = make_dataset(cfg, [store], ["a", "b"], augment=False)
    torch.manual_seed(0)
    model, loss = model_from_config(cfg)
    res = train(cfg, TrainJob(tmp_path / precision, model=model, loss_fn=loss, train_set=data, progress=False))
    return [r["loss"] for r in res.history]


def test_bf16_trains_close_to_fp32(store, tmp_path):
    fp32 = _train_losses(store, tmp_path, "fp32")
    bf16 = _train_losses(store, tmp_path, "bf16")
    assert all(math.isfinite(v) for v in bf16)
    # 5 AdamW steps from the same weights on the same batches: bf16's 8-bit mantissa, the loss in fp32
    assert bf16 == pytest.approx(fp32, rel=0.05)
    assert bf16 != fp32  # autocast really ran in bf16


def test_lr_schedules_warm_up_per_step_and_decay():
    cfg = TrainConfig(schedule="cosine", warmup_epochs=1, epochs=4, lr=1e-3, min_lr=1e-5)
    f = [lr_factor(s, cfg, steps_per_epoch=5) for s in range(20)]
    assert f[:5] == pytest.approx([0.2, 0.4, 0.6, 0.8, 1.0])  # warm-up moves every step, not every epoch
    assert all(a >= b for a, b in zip(f[5:], f[6:])) and f[-1] == pytest.approx(1e-2, abs=0.02)
    step = TrainConfig(schedule="step", step_epochs=2, step_gamma=0.5)
    assert [lr_factor(s, step, 5) for s in (0, 9, 10, 19, 20)] == [1.0, 1.0, 0.5, 0.5, 0.25]
    assert lr_factor(123, TrainConfig(), 5) == 1.0


class _Interrupted(Exception):
    pass


def test_interrupted_cosine_run_resumes_bitwise(store, tmp_path):
    cfg = small_cfg("train.epochs=2", "train.schedule=cosine", "train.warmup_epochs=0.6", "train.min_lr=0.0001")
    full = run_training(cfg, TrainingRequest(tmp_path / "full", stores=[store], val_sequences=[], progress=False))

    def stop_after_first(record):
        if record["epoch"] == 1:
            raise _Interrupted

    with pytest.raises(_Interrupted):
        run_training(cfg, TrainingRequest(tmp_path / "cut", stores=[store], val_sequences=[], progress=False,
                                          on_epoch=stop_after_first))
    resumed = run_training(cfg, TrainingRequest(tmp_path / "cut", stores=[store], val_sequences=[], progress=False,
                                                resume=True))
    a, b = (load_checkpoint(r.last_checkpoint) for r in (full, resumed))
    assert all(torch.equal(a["model"][k], b["model"][k]) for k in a["model"])
    assert [r["lr"] for r in full.history] == [r["lr"] for r in resumed.history]
    assert [r["loss"] for r in full.history] == [r["loss"] for r in resumed.history]
    lrs = [r["lr"] for r in full.history]
    assert lrs[0] > lrs[1] == pytest.approx(1e-4)  # the cosine reached min_lr at the last step
    assert a["extra"]["scheduler"]["last_epoch"] == full.history[-1]["step"]


def test_best_checkpoint_kept_while_older_ones_are_pruned(store, tmp_path):
    cfg = small_cfg("train.epochs=3", "train.keep_last=1", "train.lr=0.003")
    res = run_training(cfg, TrainingRequest(tmp_path / "run", stores=[store], progress=False))
    ckpts = tmp_path / "run" / "checkpoints"
    best = json.loads((ckpts / "best.json").read_text())
    ates = [r["val/ate_raw_m"] for r in res.history]
    assert all(math.isnan(r["val/t_rel_percent"]) for r in res.history)  # too short for drift: ATE decides
    assert best["metric"] == "val/ate_raw_m" and best["value"] == min(ates)
    assert best["epoch"] == 1 + int(np.argmin(ates))
    assert (ckpts / "best").read_text().strip() == best["checkpoint"] == res.best_checkpoint.name
    kept = sorted(p.name for p in ckpts.glob("epoch_*.pt"))
    assert kept == sorted({"epoch_0003.pt", best["checkpoint"]})
    lines = (tmp_path / "run" / "metrics.jsonl").read_text().splitlines()
    assert [json.loads(x)["epoch"] for x in lines] == [1, 2, 3]  # the record of every epoch stays

    for which in ("best", "latest"):   # `best` was chosen on the tails of the training sequences: name the file
        source = tmp_path / "run" / ("checkpoints/best" if which == "best" else "")
        assert main(["predict", str(source), str(store), "-o", str(tmp_path / which), "--no-plots",
                     "--device", "cpu"]) == 0
    used = {w: json.loads((tmp_path / w / "predict_summary.json").read_text())["checkpoint"]
            for w in ("best", "latest")}
    assert used["best"].endswith(best["checkpoint"]) and used["latest"].endswith("epoch_0003.pt")


def test_tensorboard_event_file_holds_losses_lr_router_weights_and_trajectory(store, tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    cfg = load_sections("tiny", SMALL + ["train.epochs=1"])
    run_training(cfg, TrainingRequest(tmp_path / "run", stores=[store], progress=False))
    acc = EventAccumulator(str(tmp_path / "run" / "tensorboard"), size_guidance={"images": 0})
    acc.Reload()
    scalars = set(acc.Tags()["scalars"])
    want = {"train/loss", "train/lr", "train/samples_per_s", "loss/f2f_translation", "loss/f2g_rotation",
            "loss/balance", "val/ate_raw_m", "val/rpe_rotation_deg", "router/translation/lidar",
            "router/rotation/imu"}
    assert want <= scalars, want - scalars
    metrics = [json.loads(x) for x in (tmp_path / "run" / "metrics.jsonl").read_text().splitlines()]
    assert [e.value for e in acc.Scalars("train/loss")] == pytest.approx([m["loss"] for m in metrics])
    w = [e.value for e in acc.Scalars("router/translation/lidar")]
    assert all(0 < v < 1 for v in w)
    images = acc.Images("val/trajectory")
    assert [i.step for i in images] == [1] and images[0].width > 100

    run_training(small_cfg("train.epochs=1"), TrainingRequest(tmp_path / "quiet", stores=[store], val_sequences=[],
                                                              progress=False))
    assert not (tmp_path / "quiet" / "tensorboard").exists()


def test_train_section_refuses_unknown_keys_by_name(store, tmp_path, capsys):
    cfg = load_config("tiny", SMALL)
    cfg["train"]["optimiser"] = "sgd"
    with pytest.raises(ConfigError, match=r"train: unknown key\(s\) train\.optimiser \(known: "):
        Sections.from_config(cfg)   # where a mapping (e.g. a checkpoint's config) becomes the typed sections
    path = tmp_path / "typo.yaml"
    path.write_text(yaml.safe_dump(cfg))
    assert main(["train", str(path), "--store", str(store), "--out", str(tmp_path / "r2"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "train.optimiser" in err[0]  # the key path, as a config error names it
    with pytest.raises(ConfigError, match="train.precision"):
        TrainConfig.from_dict({"precision": "fp8"})


def test_sgd_is_honoured(store, tmp_path):
    res = {}
    for opt in ("adamw", "sgd"):
        r = run_training(small_cfg("train.epochs=1", f"train.optimizer={opt}"),
                         TrainingRequest(tmp_path / opt, stores=[store], val_sequences=[], progress=False))
        res[opt] = load_checkpoint(r.last_checkpoint)
    assert "momentum_buffer" in res["sgd"]["optimizer"]["state"][0]
    assert "exp_avg" in res["adamw"]["optimizer"]["state"][0]


def test_predict_refuses_a_store_of_another_resolution(store, tmp_path, capsys):
    res = run_training(small_cfg("train.epochs=1", "model.sensors=LIO"),
                       TrainingRequest(tmp_path / "run", stores=[store], val_sequences=[], progress=False))
    meta = load_checkpoint(res.last_checkpoint)["inputs"]
    unit = [[0.0] * 6, [1.0] * 6]  # the fake store's statistics, recorded for prediction on other stores
    assert meta == {"sensors": ["lidar", "imu"], "shapes": {"lidar": [6, 8, 32], "imu": [16, 6]},
                    "statistics": {"dataset": "fake", "channels": {"lidar": unit, "imu": unit}}}
    other = make_fake_store(tmp_path / "narrow.zarr", {"c": "test"}, frames=12, lidar_hw=(8, 16))
    with pytest.raises(AdmbenchError, match=r"lidar: trained on \(6, 8, 32\), the store has \(6, 8, 16\)"):
        run_prediction(tmp_path / "run", [other], tmp_path / "pred")
    assert main(["predict", str(tmp_path / "run"), str(other), "-o", str(tmp_path / "pred2")]) == 2
    err = capsys.readouterr().err
    assert "(6, 8, 32)" in err and "(6, 8, 16)" in err and "narrow.zarr" in err
    assert not (tmp_path / "pred2" / "trajectories").exists()


@pytest.mark.skipif(torch.cuda.is_available(), reason="checks the message of a machine without CUDA")
def test_cuda_device_without_cuda_is_one_clear_line(store, tmp_path, capsys):
    code = main(["train", "tiny", "--store", str(store), "--out", str(tmp_path / "r"), "--device", "cuda"])
    err = capsys.readouterr().err.strip().splitlines()
    why = "is a CPU build" if torch.version.cuda is None else "no usable CUDA device"
    assert code == 2 and len(err) == 1 and why in err[0] and "train.device" in err[0]
    assert not (tmp_path / "r").exists()  # refused before anything was written
    ckpt = tmp_path / "r1"
    assert main(["train", "tiny", "--store", str(store), "--out", str(ckpt), "--epochs", "1", "--quiet",
                 "--set", "train.window=4", "--set", "train.stride=4"]) == 0
    capsys.readouterr()
    assert main(["predict", str(ckpt), str(store), "-o", str(tmp_path / "p"), "--device", "cuda"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].count("--device") == 2 and "train.device" not in err[0] and why in err[0], err
    from admbench.train.device import resolve_device

    with pytest.raises(ConfigError, match="'gpu0' is not a device"):
        resolve_device("gpu0")
    assert resolve_device("auto") == torch.device("cpu")


def test_persistent_workers_still_augment_per_epoch(store):
    from torch.utils.data import DataLoader, DistributedSampler

    from admbench.windows.dataset import Augment, EpochIndexSampler, WindowDataset

    data = WindowDataset([store], ["imu"], window=4, augment=Augment(imu_noise=0.5), seed=1)
    sampler = EpochIndexSampler(DistributedSampler(data, num_replicas=1, rank=0, shuffle=True, seed=0))
    loader = DataLoader(data, batch_size=4, sampler=sampler, num_workers=2, persistent_workers=True)
    epochs = []
    for epoch in (0, 1):
        sampler.set_epoch(epoch)
        epochs.append(next(iter(loader))["inputs"]["imu"])
    inline = []
    for epoch in (0, 1):
        sampler.set_epoch(epoch)
        data.set_epoch(epoch)
        idx = [i for _, i in list(sampler)[:4]]
        inline.append(torch.stack([data[i]["inputs"]["imu"] for i in idx]))
    assert torch.equal(epochs[0], inline[0]) and torch.equal(epochs[1], inline[1])
    assert not torch.equal(epochs[0], epochs[1])


def test_compile_option_wraps_the_training_model(store, tmp_path, monkeypatch):
    """`train.compile` goes through torch.compile (here its eager backend: inductor's C++ build takes minutes on a
    CPU) and trains to the same losses as the plain model; checkpoints keep the plain parameter names."""
    calls = []
    real = torch.compile

    def eager_compile(model, **kwargs):
        calls.append(type(model).__name__)
        return real(model, backend="eager")

    monkeypatch.setattr(torch, "compile", eager_compile)
    plain = run_training(small_cfg("train.epochs=1"), TrainingRequest(tmp_path / "plain", stores=[store],
                                                                      val_sequences=[], progress=False))
    compiled = run_training(small_cfg("train.epochs=1", "train.compile=true"),
                            TrainingRequest(tmp_path / "compiled", stores=[store], val_sequences=[], progress=False))
    assert calls == ["ADMFusion"]
    assert compiled.history[0]["loss"] == pytest.approx(plain.history[0]["loss"], rel=1e-4)
    assert (load_checkpoint(compiled.last_checkpoint)["model"].keys()
            == load_checkpoint(plain.last_checkpoint)["model"].keys())
