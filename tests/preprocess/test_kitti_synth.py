"""End to end on the synthetic KITTI layout: `admbench synth` output -> `admbench preprocess kitti` -> store.

IMU comes from the 100 Hz `_extract` OXTS; the ground truth is poses/00.txt. Seed 8 gives a drive that
turns (up to ~0.04 rad between frames) within the 30 frames, so the IMU check is not vacuous.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.geometry.se3 import so3_geodesic
from admbench.preprocess.readers.kitti import load_image
from admbench.preprocess.transforms.camera import resize_rgb
from admbench.preprocess.transforms.imu import N_SAMPLES, integrate_gyro
from admbench.store import open_store
from admbench.synth import generate_kitti
from admbench.synth.imu import ImuNoise
from admbench.synth.kitti import OXTS_RATE
from admbench.synth.kitti_calib import build_calib

FRAMES, SEED, IMAGE = 30, 8, (160, 48)
RGB_H, RGB_W = 32, 96


@pytest.fixture(scope="module")
def synth_store(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ksynth")
    raw_tree = tmp / "synth"
    generate_kitti(raw_tree, sequences=("00",), frames=FRAMES, seed=SEED, image_size=IMAGE, lidar_beams=32,
                   lidar_columns=512, shadows=False)
    out = tmp / "kitti.zarr"
    assert main(["preprocess", "kitti", str(raw_tree / "odometry" / "dataset"), "--raw", str(raw_tree / "raw"),
                 "--sensors", "lidar,rgb,imu", "-o", str(out), "--no-progress", "-j", "1",
                 "--lidar-height", "32", "--lidar-width", "512",
                 "--rgb-height", str(RGB_H), "--rgb-width", str(RGB_W)]) == 0
    return raw_tree, out


def test_store_passes_inspect_check(synth_store, capsys):
    _, out = synth_store
    capsys.readouterr()
    assert main(["inspect", str(out), "--check"]) == 0
    text = capsys.readouterr().out
    assert "check passed" in text
    for name in ("lidar", "rgb", "imu", "imu_valid", "pose", "time"):
        assert name in text


def test_imu_from_extract_frame0_invalid_others_valid(synth_store):
    _, out = synth_store
    seq = open_store(out)["00"]
    assert seq.attrs["imu_source"] == "extract" and seq.attrs["imu_rate_hz"] == OXTS_RATE
    assert seq.read("imu_valid").tolist() == [False] + [True] * (FRAMES - 1)
    assert list(seq.attrs["imu_invalid_reasons"]) == ["0"]
    imu = seq.read("imu")
    assert imu.shape == (FRAMES, N_SAMPLES, 6)
    assert not imu[0].any()  # invalid window: zeros flagged invalid, not made-up samples


def _gyro_tolerance(duration: float, interval: float) -> float:
    """Bound on |integrated gyro − true rotation| over one frame interval from the synthetic IMU noise.

    The synthetic gyro is truth + bias + white noise (admbench.synth.imu.ImuNoise). Over an interval T:
    - bias: |b| ≤ √3·4·(σ_b0 + σ_walk·√duration) per axis at 4σ, giving an angle error |b|·T;
    - white noise (σ per 100 Hz sample, linearly interpolated): the integral has σ·√(dt·T) per axis,
      bounded at 4σ over three axes by √3·4·σ·√(dt·T).
    Interpolating 100 Hz samples of a smooth quintic-spline rate at 16 instants and integrating them
    (trapezoidal, product of rotations) adds errors orders of magnitude below these (rate curvature · dt²).
    """
    noise, dt = ImuNoise(), 1.0 / OXTS_RATE
    bias = math.sqrt(3) * 4 * (noise.gyro_bias_sigma + noise.gyro_bias_walk * math.sqrt(duration)) * interval
    white = math.sqrt(3) * 4 * noise.gyro_sigma * math.sqrt(dt * interval)
    return bias + white


def test_imu_windows_integrate_to_gt_rotation_in_imu_frame(synth_store):
    raw_tree, out = synth_store
    seq = open_store(out)["00"]
    times, poses, imu = seq.read("time"), seq.read("pose"), seq.read("imu")
    t_cam_imu = np.asarray(seq.attrs["T_cam0_imu"])
    # The stored extrinsic is the one the generator used (calib files round it to their printed digits).
    assert np.allclose(t_cam_imu, build_calib(IMAGE).T_cam0_imu, atol=1e-6)
    r = t_cam_imu[:3, :3]
    tol = _gyro_tolerance(times[-1] - times[0] + 0.2, float(np.max(np.diff(times))))
    assert tol < 3e-4  # ~0.017°: small against the turn below
    angles, errors, unconverted = [], [], []
    for k in range(1, FRAMES):
        gt_cam = poses[k - 1][:3, :3].T @ poses[k][:3, :3]
        gt_imu = r.T @ gt_cam @ r
        est = integrate_gyro(imu[k], (times[k] - times[k - 1]) / (N_SAMPLES - 1))
        angles.append(so3_geodesic(gt_imu, np.eye(3)))
        errors.append(so3_geodesic(est, gt_imu))
        unconverted.append(so3_geodesic(est, gt_cam))
    angles, errors, unconverted = map(np.asarray, (angles, errors, unconverted))
    assert angles.max() > 100 * tol  # the drive turns: the comparison can tell a wrong frame or sign
    assert errors.max() < tol, f"worst {errors.max():.2e} rad at frame {errors.argmax() + 1}, tolerance {tol:.2e}"
    # Leaving out the cam0 <- IMU conversion fails wherever the car turns: the frame matters.
    turning = angles > 20 * tol
    assert turning.sum() > 10 and np.all(unconverted[turning] > 5 * tol)


def test_rgb_shape_and_channel_order(synth_store):
    raw_tree, out = synth_store
    seq = open_store(out)["00"]
    rgb = seq.read("rgb")
    assert rgb.shape == (FRAMES, 3, RGB_H, RGB_W) and rgb.dtype == np.uint8
    png = raw_tree / "odometry" / "dataset" / "sequences" / "00" / "image_2" / "000007.png"
    assert np.array_equal(rgb[7], resize_rgb(load_image(png, 7), RGB_H, RGB_W))


def test_lidar_and_sequence_attrs(synth_store):
    _, out = synth_store
    store = open_store(out)
    assert store.sequences() == ["00"]
    seq = store["00"]
    assert seq.attrs["split"] == "train"  # 00 is a training sequence of the paper's split
    assert seq.attrs["raw"]["drive"] == "2011_10_03_drive_0001" and seq.attrs["raw"]["start"] == 0
    lidar = seq.read("lidar", 0, 2)
    assert lidar.shape == (2, 6, 32, 512) and lidar.dtype == np.float16
    filled = np.any(lidar[:, 3:] != 0, axis=1)
    assert filled.mean() > 0.5
    assert np.allclose(np.diff(seq.read("time")), 0.1036, atol=1e-6)
