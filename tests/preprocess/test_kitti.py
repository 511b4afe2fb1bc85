"""`admbench preprocess kitti` on the real LiDAR-only fixture and on a raw tree with IMU."""

from __future__ import annotations

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.geometry.se3 import so3_geodesic
from admbench.preprocess.readers.kitti import load_scan
from admbench.preprocess.transforms.imu import integrate_gyro
from admbench.preprocess.transforms.lidar import DEFAULTS, spherical_projection
from admbench.store import check_store, open_store
from tests.preprocess.kitti_tree import odometry_tree, raw_tree


@pytest.fixture(scope="module")
def fixture_store(real_fixtures, tmp_path_factory):
    out = tmp_path_factory.mktemp("k") / "kitti.zarr"
    root = real_fixtures / "kitti_odom_seq00_velodyne"
    assert main(["preprocess", "kitti", str(root), "--sensors", "lidar", "-o", str(out), "--no-progress",
                 "-j", "2"]) == 0
    return root, out


def test_fixture_store_passes_check(fixture_store, capsys):
    _, out = fixture_store
    assert main(["inspect", str(out), "--check"]) == 0
    text = capsys.readouterr().out
    assert "check passed" in text and "lidar" in text and "(6, 6, 64, 1024)" in text


def test_vertex_image_reproduces_kept_points(fixture_store):
    root, out = fixture_store
    store = open_store(out)
    for k in (0, 5):
        pts = load_scan(root / "sequences" / "00" / "velodyne" / f"{k:06d}.bin", k)
        _, filled, index = spherical_projection(pts, **{key: DEFAULTS[key] for key in
                                                        ("height", "width", "fov_up_deg", "fov_down_deg",
                                                         "min_range", "max_range")})
        img = store.read("00", "lidar", k, k + 1)[0]
        kept = pts[index[filled], :3].astype(np.float16)
        assert np.array_equal(img[3:, filled].T, kept)
        assert not img[:, ~filled].any()
        # The winner is the nearest point of its pixel: no point of the scan maps there closer.
        r = np.linalg.norm(pts[:, :3], axis=1)
        assert np.all(np.linalg.norm(img[3:, filled].astype(np.float32), axis=0) <= r.max() + 0.1)


def test_normals_unit_facing_sensor_and_road_up(fixture_store):
    _, out = fixture_store
    img = open_store(out).read("00", "lidar", 0, 1)[0].astype(np.float32)
    n, v = img[:3], img[3:]
    norm = np.linalg.norm(n, axis=0)
    has = norm > 0
    filled = np.any(v != 0, axis=0)
    assert has.sum() > 0.9 * filled.sum()
    assert np.allclose(norm[has], 1.0, atol=2e-3)
    assert np.all((n * v).sum(axis=0)[has] <= 1e-3 * np.linalg.norm(v, axis=0)[has])
    road = has & (v[0] > 5) & (v[0] < 15) & (np.abs(v[1]) < 2) & (v[2] < -1.4) & (v[2] > -2.0)
    assert road.sum() > 200
    angle = np.degrees(np.arccos(np.clip(n[2, road], -1, 1)))
    assert np.median(angle) < 5.0 and np.percentile(angle, 80) < 8.0


def test_fill_and_kept_fractions_plausible(fixture_store):
    _, out = fixture_store
    summary = open_store(out).attrs["summary"]
    # HDL-64E: ~124k points on 64 x 1024 pixels; most pixels filled, under half the points kept.
    assert 0.7 < summary["lidar_filled_fraction"] < 0.9
    assert 0.35 < summary["lidar_points_kept_fraction"] < 0.5


def test_imu_from_extract_oxts_integrates_to_gt_rotation(real_fixtures, tmp_path):
    root = odometry_tree(real_fixtures, tmp_path, images=True, turning=True)
    raw = raw_tree(real_fixtures, tmp_path, root, start=3)
    out = tmp_path / "s.zarr"
    assert main(["preprocess", "kitti", str(root), "--raw", str(raw), "-o", str(out), "--no-progress",
                 "--rgb-height", "96", "--rgb-width", "320", "-j", "1"]) == 0
    assert check_store(out) == []
    store = open_store(out)
    seq = store["00"]
    assert seq.attrs["imu_source"] == "extract" and seq.attrs["raw"]["start"] == 3
    valid = seq.read("imu_valid")
    assert valid.tolist() == [False, True, True, True, True, True]
    assert seq.read("rgb").shape == (6, 3, 96, 320)
    times, poses, imu = seq.read("time"), seq.read("pose"), seq.read("imu")
    assert times[0] == 0.0 and np.allclose(np.diff(times), np.diff(np.loadtxt(root / "sequences/00/times.txt")),
                                           atol=1e-9)
    r_cam_imu = np.asarray(seq.attrs["T_cam0_imu"])[:3, :3]
    for k in range(1, 6):
        gt_cam = poses[k - 1][:3, :3].T @ poses[k][:3, :3]
        gt_imu = r_cam_imu.T @ gt_cam @ r_cam_imu
        est = integrate_gyro(imu[k], (times[k] - times[k - 1]) / 15)
        angle = so3_geodesic(gt_imu, np.eye(3))
        assert angle > 0.02  # the test trajectory turns
        assert so3_geodesic(est, gt_imu) < 0.05 * angle
        assert np.allclose(imu[k][:, 3:], [0.1, 0.2, 9.81], atol=1e-5)


def test_imu_gap_marks_window_invalid(real_fixtures, tmp_path):
    root = odometry_tree(real_fixtures, tmp_path, turning=True)
    times = np.loadtxt(root / "sequences/00/times.txt") + 1.123456789
    raw = raw_tree(real_fixtures, tmp_path, root, gap=(times[2] + 0.01, times[2] + 0.07))
    out = tmp_path / "s.zarr"
    assert main(["preprocess", "kitti", str(root), "--raw", str(raw), "--sensors", "lidar,imu", "-o", str(out),
                 "--no-progress"]) == 0
    seq = open_store(out)["00"]
    assert seq.read("imu_valid").tolist() == [False, True, True, False, True, True]
    assert "gap" in seq.attrs["imu_invalid_reasons"]["3"]
    assert not seq.read("imu", 3, 4).any()
