"""End to end on `admbench synth carla-loc` output: store check, handedness on a left turn, Doppler."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.geometry.se3 import matrix_to_euler
from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
from admbench.preprocess.readers.carla_loc import open_carla_loc
from admbench.preprocess.transforms.radar import RadarBEVParams
from admbench.store import check_store, open_store

SMALL = ["--camera-size", "32x24", "--lidar-channels", "16", "--lidar-points-per-second", str(16 * 360 * 10),
         "--no-shadows"]


@pytest.fixture(scope="module")
def synth_store(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("carla_synth")
    raw, out = tmp / "raw", tmp / "carla.zarr"
    assert main(["synth", "carla-loc", str(raw), "-t", "Town01", "-t", "Town05", "--frames", "30",
                 "-w", "ClearNoon", "-w", "FoggyNoon", "-d", "static", "-d", "dynamic", *SMALL]) == 0
    assert main(["preprocess", "carla-loc", str(raw), "--out", str(out), "--rgb-height", "24", "--rgb-width", "32",
                 "--no-progress", "-j", "2"]) == 0
    return raw, out


def test_synth_store_passes_inspect_check_with_the_paper_split(synth_store):
    _, out = synth_store
    assert check_store(out) == []
    assert main(["inspect", str(out), "--check"]) == 0
    store = open_store(out)
    assert len(store.sequences()) == 8
    assert store.attrs["provenance"]["splits"]["test"] == [
        "Town05/ClearNoon/static", "Town05/ClearNoon/dynamic", "Town05/FoggyNoon/static", "Town05/FoggyNoon/dynamic"]
    assert store.attrs["params"]["lidar"]["height"] == 16  # estimated from the elevation histogram
    fog = store["Town01/FoggyNoon/dynamic"]
    assert fog.attrs["lidar_source"] == "shared" and fog.attrs["conditions"]["dynamics"] == "dynamic"
    assert fog.attrs["rates_hz"] == {"imu": 100.0, "gt": 100.0, "lidar": 10.0, "rgb": 10.0, "radar": 10.0}
    assert "T_body_radar" in fog.attrs["extrinsics"]


def test_weather_changes_the_camera_not_the_lidar(synth_store):
    """One LiDAR recording per town and dynamics (CARLA's LiDAR ignores weather); fog greys the image."""
    _, out = synth_store
    store = open_store(out)
    clear, fog = store["Town01/ClearNoon/dynamic"], store["Town01/FoggyNoon/dynamic"]
    n = len(clear)
    assert np.array_equal(clear.read("lidar", 0, n), fog.read("lidar", 0, n))
    rgb_clear, rgb_fog = clear.read("rgb", 0, n).astype(float), fog.read("rgb", 0, n).astype(float)
    assert rgb_fog.std(axis=(2, 3)).mean() < 0.8 * rgb_clear.std(axis=(2, 3)).mean()   # contrast lost to the air light


def _yaw_and_gyro(store, name):
    seq = store[name]
    poses = store.read(name, "pose", 0, len(seq))
    imu = store.read(name, "imu", 0, len(seq))
    valid = store.read(name, "imu_valid", 0, len(seq))
    yaw = np.unwrap(matrix_to_euler(poses[:, :3, :3])[:, 2])
    return np.diff(yaw), imu[1:, :, 2].mean(axis=1), valid[1:]


def test_left_turn_has_positive_gyro_z_and_increasing_yaw(synth_store):
    raw, out = synth_store
    store = open_store(out)
    raw_gyro = pickle.loads((raw / "Town05" / "common_data.pkl").read_bytes())["imu"]["gyro"]
    dyaw, gz, valid = _yaw_and_gyro(store, "Town05/ClearNoon/static")
    left = valid & (dyaw > 0.003)
    assert left.sum() > 20  # Town05's drive (seed 0) turns left throughout
    assert np.all(gz[left] > 0)
    assert np.median(raw_gyro[2:, 2]) < 0  # the raw CARLA gyro reads the same left turn as negative
    dyaw_r, gz_r, valid_r = _yaw_and_gyro(store, "Town01/ClearNoon/static")
    right = valid_r & (dyaw_r < -0.003)
    assert right.sum() > 20 and np.all(gz_r[right] < 0)  # and a right turn the other way round
    # the rate itself agrees, not only its sign
    np.testing.assert_allclose(gz[left], dyaw[left] * 10, rtol=0.1, atol=0.01)


def test_doppler_of_static_structure_when_driving_straight(tmp_path):
    from admbench.synth import generate_carla_loc
    from admbench.synth.carla_loc import CarlaSensors
    from admbench.synth.trajectory import MotionLimits

    sensors = CarlaSensors(lidar_channels=16, lidar_points_per_second=16 * 360 * 10, camera_width=32, camera_height=24)
    straight = MotionLimits(min_radius=1e9, max_grade=0.0, stop_probability=0.0, max_speed=10.0)
    generate_carla_loc(tmp_path / "raw", towns=("Town02",), frames=12, weathers=("ClearNoon",), dynamics=("static",),
                       sensors=sensors, shadows=False, motion=straight)
    spec = open_carla_loc(tmp_path / "raw", sensors=("radar",), handedness_check="off")
    run_preprocess({}, PreprocessRequest(spec, tmp_path / "s.zarr", progress=False))
    store = open_store(tmp_path / "s.zarr")
    name = "Town02/ClearNoon/static"
    bev = store.read(name, "radar_bev", 0, 12).astype(np.float64)
    times = store.read(name, "time", 0, 12)
    gt = pickle.loads((tmp_path / "raw/Town02/common_data.pkl").read_bytes())["gt"]
    p = RadarBEVParams()
    checked = 0
    for k, t in enumerate(times):
        i = int(np.argmin(np.abs(gt["timestamp"] - t)))
        a, b = max(i - 1, 0), min(i + 1, len(gt["timestamp"]) - 1)
        v = np.linalg.norm(gt["location"][b] - gt["location"][a]) / (gt["timestamp"][b] - gt["timestamp"][a])
        assert v > 2.0
        occ = bev[k, 0] > 0
        rows, cols = np.nonzero(occ)
        xc, yc = p.x_min + (rows + 0.5) * p.resolution, p.y_min + (cols + 0.5) * p.resolution
        expected = -v * np.cos(np.arctan2(yc, xc))
        # cos(altitude) >= cos(15°) in a 30° vertical FOV; half a cell of azimuth; float16 rounding
        half = np.hypot(p.resolution, p.resolution) / 2 / np.hypot(xc, yc)
        tol = v * (1 - np.cos(np.radians(15)) + np.sin(np.radians(15) + half) * half) + 0.02
        err = bev[k, 2][occ] - expected
        assert np.all(np.abs(err) <= tol), (k, np.abs(err).max())
        # with the cell's mean height the altitude term is accounted for too: much tighter
        rho = np.hypot(xc, yc)
        expected_alt = expected * rho / np.hypot(rho, bev[k, 1][occ])
        assert np.median(np.abs(bev[k, 2][occ] - expected_alt)) < 0.02 * v
        checked += occ.sum()
    assert checked > 300
