"""Synthetic CARLA-Loc: documented layout and keys, CARLA conventions, weather degradations, physics."""

from __future__ import annotations

import filecmp
import pickle
import re
from pathlib import Path

import cv2
import numpy as np
import open3d as o3d
import pytest
import yaml

from admbench.errors import InputError
from admbench.geometry.se3 import euler_to_matrix, so3_geodesic
from admbench.synth import generate_carla_loc
from admbench.synth.carla_loc import CarlaSensors
from admbench.synth.common import stream
from admbench.synth.trajectory import procedural_trajectory
from admbench.synth.weather import degradation_parameters, degrade_image
from admbench.synth.world import World

SENSORS = CarlaSensors(camera_width=64, camera_height=48, lidar_channels=16, lidar_points_per_second=16 * 256 * 10)
N = 14
F = np.diag([1.0, -1.0, 1.0])


@pytest.fixture(scope="module")
def town(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("carla") / "synth"
    generate_carla_loc(out, towns=("Town05",), frames=N, seed=11, sensors=SENSORS)
    return out / "Town05"


def _load(p: Path):
    with open(p, "rb") as f:
        return pickle.load(f)


def _files(folder: Path) -> list[Path]:
    return sorted(folder.iterdir(), key=lambda p: int(re.search(r"\d+", p.name).group()))


def _pose(common, i: int) -> np.ndarray:
    """GT vehicle pose (right-handed) at GT sample i, converted back from CARLA's conventions."""
    pitch, yaw, roll = np.deg2rad(common["gt"]["rotation"][i])
    T = np.eye(4)
    T[:3, :3] = euler_to_matrix(np.array([roll, -pitch, -yaw]))
    T[:3, 3] = F @ common["gt"]["location"][i]
    return T


def _mount(cfg, name) -> np.ndarray:
    e = cfg["extrinsics"][name]
    T = np.eye(4)
    T[:3, 3] = F @ [e["x"], e["y"], e["z"]]
    return T


def test_layout_keys_and_types(town):
    common = _load(town / "common_data.pkl")
    assert set(common) == {"imu", "gt", "lidar", "cam_left", "cam_right", "radar"}
    for group in common.values():
        for arr in group.values():
            assert isinstance(arr, np.ndarray) and arr.dtype == np.float64
    assert np.allclose(np.diff(common["imu"]["timestamp"]), 0.01)
    assert np.array_equal(common["gt"]["timestamp"], common["imu"]["timestamp"])
    for key in ("lidar", "cam_left", "cam_right", "radar"):
        assert np.allclose(np.diff(common[key]["timestamp"]), 0.1) and len(common[key]["timestamp"]) == N
        assert np.isin(common[key]["timestamp"], common["imu"]["timestamp"]).all()  # synchronous ticks
    # CARLA IMU warm-up artefacts: sample 0 pure gravity, sample 1 a spike; then ~g on +z.
    assert np.allclose(common["imu"]["acc"][0], [0, 0, 9.81])
    assert np.linalg.norm(common["imu"]["acc"][1]) > 100
    assert 9.0 < np.median(common["imu"]["acc"][2:, 2]) < 10.6
    cfg = yaml.safe_load((town / "sensor_config.yaml").read_text())
    for dyn in ("static", "dynamic"):
        lidar, seg, radar = _files(town / "lidar" / dyn), _files(town / "seg_lidar" / dyn), _files(town / "radar" / dyn)
        assert len(lidar) == len(seg) == len(radar) == N
        pts, tags = _load(lidar[3]), _load(seg[3])
        assert pts.dtype == np.float32 and pts.shape[1] == 4 and tags.dtype == np.uint32 and len(tags) == len(pts)
        assert set(np.unique(tags)) <= {0, 1, 3, 5, 7, 8, 9, 10}
        # Channel-major, channel 0 the highest beam: elevation never increases along the buffer.
        elev = np.degrees(np.arctan2(pts[:, 2], np.hypot(pts[:, 0], pts[:, 1])))
        ring = np.round((cfg["lidar"]["upper_fov"] - elev)
                        / ((cfg["lidar"]["upper_fov"] - cfg["lidar"]["lower_fov"]) / 15))
        assert np.all(np.diff(ring) >= 0)
        rad = _load(radar[3])
        assert rad.dtype == np.float32 and rad.shape[1] == 4 and len(rad) > 0
        for weather in ("ClearNoon", "FoggyNoon", "RainyNight"):
            for cam in ("stereo_l", "stereo_r"):
                imgs = _files(town / weather / dyn / cam)
                assert len(imgs) == N and cv2.imread(str(imgs[0])).shape == (48, 64, 3)
        for weather in ("FoggyNoon", "RainyNight"):   # weather changes the cameras only, as CARLA renders it
            assert not (town / weather / dyn / "lidar").exists()
    assert cfg["camera"]["width"] == 64 and cfg["lidar"]["channels"] == 16
    assert cfg["degradations"]["FoggyNoon"]["visibility_m"] > 0


def test_imu_integration_reproduces_ground_truth_over_one_second(town):
    """CARLA-frame IMU, converted back (acc (x,-y,z), gyro (-x,y,-z)), integrated from the true state for 1 s.

    Tolerance as for KITTI: 4 sigma initial accelerometer bias 0.08 m/s^2 -> 4 cm, plus ~1 cm of
    white noise, gyro bias and integration error: 6 cm; attitude 3 mrad.
    """
    c = _load(town / "common_data.pkl")
    acc, gyro = c["imu"]["acc"] @ F, -(c["imu"]["gyro"] @ F)
    g = np.array([0.0, 0.0, -9.81])
    j0, n, dt = 10, 100, 0.01
    T0 = _pose(c, j0)
    R, p = T0[:3, :3], T0[:3, 3]
    v = (F @ (c["gt"]["location"][j0 + 1] - c["gt"]["location"][j0 - 1])) / (2 * dt)
    for j in range(j0, j0 + n):
        w = 0.5 * (gyro[j] + gyro[j + 1]) * dt
        ang = np.linalg.norm(w)
        K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        R1 = R @ (np.eye(3) + np.sin(ang) / ang * K + (1 - np.cos(ang)) / ang**2 * K @ K)
        a0, a1 = R @ acc[j] + g, R1 @ acc[j + 1] + g
        p = p + v * dt + (2 * a0 + a1) / 6 * dt**2
        v = v + 0.5 * (a0 + a1) * dt
        R = R1
    T1 = _pose(c, j0 + n)
    assert np.linalg.norm(p - T1[:3, 3]) < 0.06
    assert so3_geodesic(R, T1[:3, :3]) < 3e-3


def _world(seed=11, frames=N):
    traj = procedural_trajectory((frames - 1) * 0.1, stream(seed, "carla-trajectory", "Town05"))
    return World(traj, stream(seed, "carla-world", "Town05"), 0.0)


def test_lidar_lies_on_surfaces_and_radar_doppler_is_minus_ego_velocity(town):
    c = _load(town / "common_data.pkl")
    cfg = yaml.safe_load((town / "sensor_config.yaml").read_text())
    world = _world()
    mesh = o3d.t.geometry.RaycastingScene()
    mesh.add_triangles(o3d.core.Tensor(world.static.vertices), o3d.core.Tensor(world.static.triangles))
    k = 7
    i = int(np.searchsorted(c["gt"]["timestamp"], c["lidar"]["timestamp"][k]))
    T_w_v = _pose(c, i)
    pts = _load(town / "lidar" / "static" / f"{k}.pkl")[:, :3] @ F          # back to right-handed
    T = T_w_v @ _mount(cfg, "lidar")
    dist = mesh.compute_distance(o3d.core.Tensor((pts @ T[:3, :3].T + T[:3, 3]).astype(np.float32))).numpy()
    assert np.quantile(dist, 0.99) < 0.01   # noise-free CARLA ray caster; float32 and GT print precision ~1 mm
    # Radar: static world -> velocity = -v_radar . ray. v_radar from GT by central difference (error ~1e-4 m/s).
    T_r = _mount(cfg, "radar")
    pos = lambda j: (_pose(c, j) @ T_r)[:3, 3]  # noqa: E731
    v_radar = (pos(i + 1) - pos(i - 1)) / 0.02
    rad = _load(town / "radar" / "static" / f"{k}.pkl").astype(np.float64)
    vel, az, alt = rad[:, 0], rad[:, 1], rad[:, 2]
    d_ue = np.stack([np.cos(alt) * np.cos(az), np.cos(alt) * np.sin(az), np.sin(alt)], axis=1)
    d_w = (d_ue @ F) @ (T_w_v @ T_r)[:3, :3].T
    assert np.abs(np.linalg.norm(v_radar)) > 1.0
    assert np.allclose(vel, -d_w @ v_radar, atol=0.01)
    # Detections lie on surfaces too (depth along the ray).
    hit = (T_w_v @ T_r)[:3, 3] + rad[:, 3:4] * d_w
    assert np.quantile(mesh.compute_distance(o3d.core.Tensor(hit.astype(np.float32))).numpy(), 0.99) < 0.01


def test_weather_degrades_cameras_and_dynamic_scenes_move(town):
    k = 5
    # Fog attenuates with depth: a near surface keeps its colour, a far one fades to the air light.
    fog = degradation_parameters("FoggyNoon", np.random.default_rng(0))
    rgb = np.zeros((2, 1, 3))
    depth = np.array([[2.0], [200.0]])
    out = degrade_image(rgb, depth, np.zeros((2, 3)), fog, np.random.default_rng(0))
    assert out[0, 0].mean() < 0.1 and np.allclose(out[1, 0], fog["air_light_rgb"], atol=0.01)
    img = {w: cv2.imread(str(town / w / "static" / "stereo_l" / f"{k}.png")).astype(np.float64)
           for w in ("ClearNoon", "FoggyNoon", "RainyNight")}
    assert img["FoggyNoon"].std() < 0.7 * img["ClearNoon"].std()          # contrast loss
    assert img["RainyNight"].mean() < 0.5 * img["ClearNoon"].mean()       # night
    lap = lambda a: np.abs(np.diff(a, axis=1)).mean()  # noqa: E731
    assert lap(img["RainyNight"]) > 0.5 * lap(img["ClearNoon"])  # noise keeps high frequencies despite the dark
    # Dynamic scenes differ from static ones through moving vehicles (tag 10) only.
    car_diff = []
    for j in range(N):
        s_tags = _load(town / "seg_lidar" / "static" / f"{j}.pkl")
        d_tags = _load(town / "seg_lidar" / "dynamic" / f"{j}.pkl")
        car_diff.append(np.sum(d_tags == 10) - np.sum(s_tags == 10))
    assert max(car_diff) > 10   # a moving car is seen (~30 returns at this small LiDAR size)


def test_same_seed_identical_whatever_the_worker_count_other_seed_differs_and_bad_input(town, tmp_path):
    again = tmp_path / "again"
    generate_carla_loc(again, towns=("Town05",), frames=N, seed=11, sensors=SENSORS, workers=2)   # fixture: 1 process
    files = sorted(str(p.relative_to(town)) for p in town.rglob("*") if p.is_file())
    assert files == sorted(str(p.relative_to(again / "Town05")) for p in (again / "Town05").rglob("*") if p.is_file())
    _, mismatch, errors = filecmp.cmpfiles(town, again / "Town05", files, shallow=False)
    assert not mismatch and not errors
    other = tmp_path / "other"
    generate_carla_loc(other, towns=("Town05",), frames=3, seed=12, sensors=SENSORS, weathers=("ClearNoon",),
                       dynamics=("static",))
    assert not np.array_equal(_load(other / "Town05" / "lidar" / "static" / "0.pkl"),
                              _load(town / "lidar" / "static" / "0.pkl"))
    with pytest.raises(InputError, match="unknown weather"):
        generate_carla_loc(tmp_path / "bad", weathers=("Sunny",), frames=3)
    assert not (tmp_path / "bad").exists()
    with pytest.raises(InputError, match="workers must be at least 1"):
        generate_carla_loc(tmp_path / "bad", frames=3, workers=0)
    assert not (tmp_path / "bad").exists()


def test_interrupted_run_resumes_from_its_finished_frames_to_identical_bytes(town, tmp_path, monkeypatch):
    from admbench.synth import carla_loc

    real_call = carla_loc._TownFrameWriter.__call__
    rendered: list[int] = []

    def interrupt_at_5(self, k):
        if k == 5:
            raise KeyboardInterrupt
        return real_call(self, k)

    def counting(self, k):
        rendered.append(k)
        return real_call(self, k)

    out = tmp_path / "resumed"
    monkeypatch.setattr(carla_loc._TownFrameWriter, "__call__", interrupt_at_5)
    with pytest.raises(KeyboardInterrupt):
        generate_carla_loc(out, towns=("Town05",), frames=N, seed=11, sensors=SENSORS, workers=1)
    assert not out.exists() and out.with_name("resumed.partial").is_dir()
    monkeypatch.setattr(carla_loc._TownFrameWriter, "__call__", counting)
    generate_carla_loc(out, towns=("Town05",), frames=N, seed=11, sensors=SENSORS, workers=1)
    assert rendered == list(range(5, N))
    files = sorted(str(p.relative_to(town)) for p in town.rglob("*") if p.is_file())
    assert files == sorted(str(p.relative_to(out / "Town05")) for p in (out / "Town05").rglob("*") if p.is_file())
    _, mismatch, errors = filecmp.cmpfiles(town, out / "Town05", files, shallow=False)
    assert not mismatch and not errors and not (out / ".resume").exists()
