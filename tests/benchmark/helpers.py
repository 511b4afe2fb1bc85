"""Small sensor arrays with structure (a scan of walls and ground, a textured image, smooth IMU windows)."""

from __future__ import annotations

import functools

import numpy as np

from admbench.degrade.context import SequenceContext
from admbench.degrade.lidar import with_normals
from admbench.preprocess.transforms.lidar import spherical_projection

PARAMS = {"height": 16, "width": 128, "fov_up_deg": 3.0, "fov_down_deg": -25.0, "min_range": 0.5,
          "max_range": 120.0, "max_depth_jump": 0.2}
N_FRAMES = 12


def scan(frame: int) -> np.ndarray:
    return _scan(frame).copy()


@functools.cache
def _scan(frame: int) -> np.ndarray:
    """(6, 16, 128) LiDAR frame: a street (walls at y = ±6 m, ground at z = -1.7 m, a far wall), moving in x."""
    rng = np.random.default_rng(frame)
    x = rng.uniform(-60, 60, 40000)
    walls = np.stack([x, np.where(rng.random(x.size) < 0.5, -6.0, 6.0), rng.uniform(-1.7, 3, x.size)], 1)
    ground = np.stack([rng.uniform(-40, 40, 40000), rng.uniform(-6, 6, 40000), np.full(40000, -1.7)], 1)
    far = np.stack([np.full(5000, 45.0), rng.uniform(-6, 6, 5000), rng.uniform(-1.7, 8, 5000)], 1)
    pts = np.concatenate([walls, ground, far]) - [0.5 * frame, 0, 0]
    vertex, _, _ = spherical_projection(pts, **{k: PARAMS[k] for k in PARAMS if k != "max_depth_jump"})
    return with_normals(vertex)


def lidar(frames: np.ndarray) -> np.ndarray:
    return np.stack([scan(int(f)) for f in frames])


def rgb(frames: np.ndarray) -> np.ndarray:
    """(F, 3, 24, 64) images 0..255: stripes plus noise (blur and darkening both change them)."""
    out = []
    for f in frames:
        rng = np.random.default_rng(100 + int(f))
        u = np.arange(64)
        base = 128 + 100 * np.sign(np.sin(u / 3.0 + f))[None, None, :] * np.ones((3, 24, 1))
        out.append(np.clip(base + rng.normal(0, 10, base.shape), 0, 255))
    return np.stack(out).astype(np.float32)


def imu_sequence() -> tuple[np.ndarray, np.ndarray]:
    """(N, 16, 6) windows of a turning drive (gyro z and accel x vary smoothly), validity (frame 0 invalid)."""
    t = np.arange(N_FRAMES) * 0.1
    imu = np.zeros((N_FRAMES, 16, 6), np.float32)
    for k in range(1, N_FRAMES):
        inst = np.linspace(t[k - 1], t[k], 16)
        imu[k, :, 2] = 0.3 * np.sin(3 * inst)
        imu[k, :, 3] = 1.0 + np.cos(2 * inst)
        imu[k, :, 5] = 9.81
    valid = np.ones(N_FRAMES, bool)
    valid[0] = False
    return imu, valid


def context(seed: int = 0, sequence: str = "05") -> SequenceContext:
    imu, valid = imu_sequence()
    return SequenceContext(sequence, N_FRAMES, seed, np.arange(N_FRAMES) * 0.1, dict(PARAMS),
                           imu=lambda: imu, imu_valid=lambda: valid)


def window(frames: np.ndarray) -> dict[str, np.ndarray]:
    """Every sensor's raw array over ``frames`` (IMU: the steps ending at them)."""
    imu, _ = imu_sequence()
    return {"lidar": lidar(frames), "rgb": rgb(frames), "imu": imu[frames]}
