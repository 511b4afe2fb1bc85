"""Small stores written directly through `StoreWriter`, for trainer tests that need no raw data.

The trajectory curves in 3-D (evo's alignment needs non-collinear paths); the IMU windows carry
the true body rates and velocity so that the signal is learnable; LiDAR images are noise.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from admbench.geometry.se3 import euler_to_matrix, make_pose
from admbench.store import ArraySpec, StoreWriter


def curving_poses(n: int, seed: int, dt: float = 0.1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses (n,4,4), body rates (n,3) and body velocities (n,3) of a smooth 3-D drive."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    yaw_rate = 0.25 * np.sin(0.4 * t + rng.uniform(0, 6)) + rng.uniform(-0.1, 0.1)
    pitch = 0.03 * np.sin(0.3 * t)
    speed = 6.0 + 2.0 * np.sin(0.2 * t + rng.uniform(0, 6))
    yaw = np.cumsum(yaw_rate) * dt
    rot = euler_to_matrix(np.stack([np.zeros(n), pitch, yaw], axis=1))
    vel_world = rot[:, :, 0] * speed[:, None]
    pos = np.cumsum(vel_world, axis=0) * dt
    poses = make_pose(rot, pos - pos[0])
    rates = np.stack([np.zeros(n), np.gradient(pitch, dt), yaw_rate], axis=1)
    vel_body = np.stack([speed, np.zeros(n), np.zeros(n)], axis=1)
    return poses, rates, vel_body


def make_fake_store(path: Path, sequences: dict[str, str] | None = None, frames: int = 36,
                    lidar_hw: tuple[int, int] = (8, 32), seed: int = 0, shard: int = 16,
                    fmt_version: int | None = None, nan_lidar: tuple[str, int] | None = None,
                    dataset: str = "fake", params: dict | None = None, statistics: dict | None = None) -> Path:
    """A complete store with `lidar`, `imu`, `imu_valid`, `pose`, `time` for each sequence -> split.

    ``nan_lidar=(sequence, frame)`` writes one NaN into that LiDAR frame through the writer, so the
    store is consistent (its hashes match) and only its content is bad. ``dataset`` and ``params`` are recorded
    as a reader would (the metadata hash covers them, so a store is never edited after it is written).
    """
    sequences = sequences or {"a": "train", "b": "train", "c": "test"}
    writer = StoreWriter(path, dataset=dataset, params={"lidar_hw": list(lidar_hw), **(params or {})},
                         shard_frames=shard)
    arrays = [ArraySpec("time", (), "float64"), ArraySpec("pose", (4, 4), "float64"),
              ArraySpec("frame_valid", (), "bool"), ArraySpec("imu", (16, 6), "float32"),
              ArraySpec("imu_valid", (), "bool"), ArraySpec("lidar", (6, *lidar_hw), "float16", image=True)]
    rng = np.random.default_rng(seed)
    for i, (name, split) in enumerate(sequences.items()):
        poses, rates, vel = curving_poses(frames, seed + i)
        imu = np.concatenate([np.repeat(rates[:, None], 16, 1), np.repeat(vel[:, None], 16, 1)], axis=2)
        imu = (imu + rng.normal(0, 0.01, imu.shape)).astype(np.float32)
        imu_valid = np.ones(frames, bool)
        imu_valid[0] = False
        imu[0] = 0
        lidar = rng.normal(0, 1, (frames, 6, *lidar_hw)).astype(np.float16)
        if nan_lidar is not None and nan_lidar[0] == name:
            lidar[nan_lidar[1], 2, 3, 4] = np.nan
        writer.sequence(name, frames, arrays, {"split": split})
        for s in range(0, frames, shard):
            e = min(frames, s + shard)
            writer.write_block(name, s, {"time": np.arange(s, e) * 0.1, "pose": poses[s:e],
                                         "frame_valid": np.ones(e - s, bool), "imu": imu[s:e],
                                         "imu_valid": imu_valid[s:e], "lidar": lidar[s:e]}, {"n": e - s})
    stats = {"imu": {"mean": [0.0] * 6, "std": [1.0] * 6}, "lidar": {"mean": [0.0] * 6, "std": [1.0] * 6}}
    writer.finish({"statistics": {**stats, **(statistics or {})}}, {})
    if fmt_version is not None:
        import zarr

        zarr.open_group(str(path), mode="r+").attrs["admbench_format"] = fmt_version
    return path
