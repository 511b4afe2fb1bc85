"""`admbench experiment routing`: the router follows a degraded IMU (a controlled case, fixed seed).

The IMU is the sensor this small model relies on (degrading it raises the pose loss by ~60 %, degrading
the camera changes nothing), so it is the one whose weight the router has a reason to lower. At this
budget (3 epochs, ~70 optimiser steps) the translation weight drops to ~0.8 of its clean value (it rose
to ~1.16 before the per-sensor attention router got its residual); the paper-level target, at least
halving, needs a longer run than a test can afford."""

import json

import pytest

from admbench.cli.main import main
from admbench.synth import generate_kitti
from admbench.synth.trajectory import MotionLimits


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("routing")
    raw = tmp / "raw"
    generate_kitti(raw, sequences=("00", "01", "02", "05"), frames=70, seed=3, image_size=(160, 48), lidar_beams=32,
                   lidar_columns=384, shadows=False, motion=MotionLimits(stop_probability=0.0))
    out = tmp / "kitti.zarr"
    assert main(["preprocess", "kitti", str(raw / "odometry" / "dataset"), "--raw", str(raw / "raw"), "-o", str(out),
                 "--no-progress", "-j", "2", "--lidar-height", "32", "--lidar-width", "128",
                 "--rgb-height", "32", "--rgb-width", "96"]) == 0
    return out


def test_bad_degradation_is_one_clear_line(tmp_path, capsys):
    assert main(["experiment", "routing", str(tmp_path / "none.zarr"), str(tmp_path / "out"), "--train", "00",
                 "--test", "05", "--degrade", "rgb=blur"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown kind 'blur'" in err[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_imu_weight_drops_on_degraded_steps(store, tmp_path):
    out = tmp_path / "exp"
    assert main(["experiment", "routing", str(store), str(out), "--train", "00,01,02", "--test", "05",
                 "--degrade", "imu=noise:0.5", "--prob", "0.5", "--epochs", "3", "--span", "12"]) == 0
    res = json.loads((out / "routing.json").read_text())
    w = res["models"]["degradation-trained"]["weights"]["translation"]
    assert w["degraded"] <= 0.9 * w["clean"], w          # measured 0.282 / 0.354 = 0.80 at this seed
    assert res["headline"]["weight_ratio"]["translation"] == pytest.approx(w["degraded"] / w["clean"])
    assert (out / "routing_fig5.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    meta = json.loads((out / "predictions" / "degradation_trained" / "degraded" / "predict_summary.json").read_text())
    assert meta["test_degradation"]["degradations"] == ["imu=noise:0.5"]
    assert meta["training_augment"]["degrade_prob"] == 0.5
