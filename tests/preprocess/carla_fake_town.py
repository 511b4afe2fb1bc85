"""A tiny fake CARLA-Loc tree in the raw layout (left-handed CARLA data), for the reader tests.

The ego drives straight along +x at `speed`, then turns LEFT at `turn_rate` (right-handed yaw rate > 0,
so CARLA yaw decreases and CARLA's gyro z is negative). LiDAR: `channels` beams from +10° to -30°,
a cylinder wall of radius 20 m; radar: static structure, so velocity = -v·cos(alt)·cos(az).
"""

from __future__ import annotations

import pickle
from pathlib import Path

import cv2
import numpy as np

T0 = 2.0


def ego_motion(t: np.ndarray, speed: float, turn_rate: float, t_turn: float):
    """Right-handed position (N,3), yaw (N,), yaw rate (N,), body acceleration (N,3) at times t."""
    tau = np.clip(t - t_turn, 0, None)
    yaw = turn_rate * tau
    wz = np.where(t > t_turn, turn_rate, 0.0)
    x = np.where(t <= t_turn, speed * (t - T0), speed * (t_turn - T0))
    y = np.zeros_like(t)
    if turn_rate:
        x = x + np.where(t > t_turn, speed / turn_rate * np.sin(yaw), 0.0)
        y = np.where(t > t_turn, speed / turn_rate * (1 - np.cos(yaw)), 0.0)
    pos = np.stack([x, y, np.zeros_like(t)], axis=1)
    acc = np.stack([np.zeros_like(t), speed * wz, np.full_like(t, 9.81)], axis=1)  # centripetal + gravity
    return pos, yaw, wz, acc


def lidar_scan(channels=16, step_deg=2.0, radius=20.0, drop=()):
    elev = np.radians(np.linspace(10.0, -30.0, channels))
    az = np.radians(np.arange(-180.0 + step_deg / 2, 180.0, step_deg))
    rows = []
    for i, e in enumerate(elev):  # channel-major, channel 0 = highest
        if i in drop:
            continue
        r = radius / np.cos(e) if e > np.radians(-5) else 1.7 / np.sin(-e)  # wall above, ground below
        h = r * np.cos(e)
        rows.append(np.stack([h * np.cos(az), h * np.sin(az), np.full_like(az, r * np.sin(e)),
                              np.full_like(az, 0.5)], axis=1))
    pts = np.concatenate(rows).astype(np.float32)
    pts[:, 1] *= -1  # stored left-handed
    return pts


def radar_frame(speed, n=120, seed=0):
    rng = np.random.default_rng(seed)
    az_rh = rng.uniform(-np.radians(15), np.radians(15), n)
    alt = rng.uniform(-np.radians(5), np.radians(5), n)
    depth = rng.uniform(5, 90, n)
    vel = -speed * np.cos(alt) * np.cos(az_rh)
    return np.stack([vel, -az_rh, alt, depth], axis=1).astype(np.float32)  # CARLA azimuth: to the right


def _dump(obj, path: Path):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(pickle.dumps(obj))


def make_fake_carla(root: Path, towns=("Town01", "Town05"), weathers=("ClearNoon",), dynamics=("static",),
                    n_frames=20, speed=5.0, turn_rate=0.3, t_turn=None, channels=16, weather_lidar=False,
                    common_overrides=None) -> Path:
    root = Path(root)
    t_turn = T0 + 0.4 * n_frames / 10 if t_turn is None else t_turn
    t_imu = T0 + np.arange(n_frames * 10 + 10) / 100.0 - 0.05
    t_frame = T0 + np.arange(n_frames) / 10.0
    for town in towns:
        pos, yaw, wz, acc = ego_motion(t_imu, speed, turn_rate, t_turn)
        acc_c = acc.copy()
        acc_c[:, 1] *= -1
        acc_c[0] = [0, 0, 9.81]
        acc_c[1] = [400.0, -300.0, 900.0]  # CARLA's first-difference spike
        gyro_c = np.stack([np.zeros_like(wz), np.zeros_like(wz), -wz], axis=1)
        loc_c = pos * np.array([1, -1, 1]) + np.array([100.0, 50.0, 0.3])
        rot_c = np.stack([np.zeros_like(yaw), -np.degrees(yaw) + 0.0, np.zeros_like(yaw)], axis=1)
        common = {"imu": {"acc": acc_c, "gyro": gyro_c, "timestamp": t_imu},
                  "lidar": {"timestamp": t_frame}, "cam_left": {"timestamp": t_frame},
                  "cam_right": {"timestamp": t_frame}, "radar": {"timestamp": t_frame},
                  "gt": {"timestamp": t_imu.copy(), "location": loc_c, "rotation": rot_c}}
        for k, v in (common_overrides or {}).items():
            common[k] = v
        _dump(common, root / town / "common_data.pkl")
        for dyn in dynamics:
            for k in range(n_frames):
                _dump(lidar_scan(channels), root / town / "lidar" / dyn / f"{k}.pkl")
                _dump(radar_frame(speed, seed=k), root / town / "radar" / dyn / f"{k}.pkl")
            for w in weathers:
                for side in ("stereo_l", "stereo_r"):
                    d = root / town / w / dyn / side
                    d.mkdir(parents=True, exist_ok=True)
                    for k in range(n_frames):
                        img = np.zeros((6, 8, 3), np.uint8)
                        img[..., 0] = 200  # blue in BGR
                        img[0, 0, 2] = k
                        cv2.imwrite(str(d / f"{k}.png"), img)
                if weather_lidar:
                    for k in range(n_frames):
                        _dump(lidar_scan(channels)[::2], root / town / w / dyn / "lidar" / f"{k}.pkl")
    return root
