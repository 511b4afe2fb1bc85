"""`admbench inspect --check`: verify a store end to end, one precise message per problem.

Checks the format version and completeness, that every sequence has its arrays with the
shapes and dtypes of DESIGN §3, no NaN/inf in valid frames, unit-length sensor-facing normals,
increasing times, proper SE(3) poses without jumps, the content hash of every block, and
finite statistics.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from admbench.geometry.se3 import is_rotation
from admbench.store.format import FORMAT_VERSION, PROGRESS_FILE, StoreError
from admbench.store.reader import SequenceView, open_store

#: dtype of every array a store may hold (DESIGN §3).
DTYPES = {"time": "float64", "pose": "float64", "frame_valid": "bool", "imu": "float32", "imu_valid": "bool",
          "lidar": "float16", "rgb": "uint8", "radar_bev": "float16"}
#: Largest plausible translation between consecutive frames (m); 10 m at 10 Hz is 360 km/h.
MAX_STEP_M = 10.0


def _expected_shapes(params: dict[str, Any]) -> dict[str, tuple[int, ...]]:
    shapes: dict[str, tuple[int, ...]] = {"time": (), "pose": (4, 4), "frame_valid": (), "imu": (16, 6),
                                          "imu_valid": ()}
    if "lidar" in params:
        shapes["lidar"] = (6, params["lidar"]["height"], params["lidar"]["width"])
    if "rgb" in params:
        shapes["rgb"] = (3, params["rgb"]["height"], params["rgb"]["width"])
    return shapes


def check_store(path: str | Path, max_step_m: float = MAX_STEP_M) -> list[str]:
    """All problems found in the store at `path` (empty list: the store is sound)."""
    path = Path(path)
    try:
        store = open_store(path, allow_incomplete=True)
    except StoreError as exc:
        return [str(exc)]
    problems: list[str] = []
    if not store.complete:
        problems.append(f"{path}: incomplete store (complete=false); re-run the preprocess command to finish it")
    if (path / PROGRESS_FILE).exists() and store.complete:
        problems.append(f"{path}: complete store still holds its progress journal {PROGRESS_FILE}")
    params = store.attrs.get("params", {})
    shapes = _expected_shapes(params)
    block = int(store.attrs.get("shard_frames", 64))
    listed = store.attrs.get("sequences", [])
    if not listed:
        problems.append(f"{path}: no sequences")
    for name in listed:
        if name not in store.root:
            problems.append(f"{path}: sequence {name!r} is listed but has no group")
            continue
        problems += _check_sequence(store[name], shapes, block, max_step_m, store.complete)
    for stream, stats in store.statistics.items():
        for key in ("mean", "std"):
            if not np.all(np.isfinite(stats.get(key, [np.nan]))):
                problems.append(f"{path}: statistics of {stream}: {key} is not finite")
    if store.complete and not store.statistics:
        problems.append(f"{path}: complete store without statistics")
    return problems


def _check_sequence(seq: SequenceView, shapes: dict[str, tuple[int, ...]], block: int, max_step_m: float,
                    complete: bool) -> list[str]:
    from admbench.preprocess.pipeline import block_hash, sequence_hash

    where = seq.name
    problems: list[str] = []
    n = len(seq)
    for name in ("time", "pose", "frame_valid"):
        if name not in seq.arrays:
            problems.append(f"{where}: missing array {name!r}")
    if "imu" in seq.arrays and "imu_valid" not in seq.arrays:
        problems.append(f"{where}: has imu but no imu_valid")
    for name, arr in seq.arrays.items():
        if arr.shape[0] != n:
            problems.append(f"{where}/{name}: {arr.shape[0]} frames, the sequence has {n}")
        if name in shapes and tuple(arr.shape[1:]) != shapes[name]:
            problems.append(f"{where}/{name}: frame shape {tuple(arr.shape[1:])}, expected {shapes[name]}")
        if name in DTYPES and str(arr.dtype) != DTYPES[name]:
            problems.append(f"{where}/{name}: dtype {arr.dtype}, expected {DTYPES[name]}")
    if problems or n == 0:
        return problems + ([f"{where}: no frames"] if n == 0 else [])
    hashes = []
    last_time, last_pose = None, None
    for start in range(0, n, block):
        stop = min(start + block, n)
        data = {name: arr[start:stop] for name, arr in seq.arrays.items()}
        hashes.append(block_hash(data))
        valid = data["frame_valid"]
        for name, values in data.items():
            if values.dtype.kind == "f":
                bad = ~np.isfinite(values.reshape(len(values), -1)).all(axis=1) & valid
                for i in np.flatnonzero(bad)[:3]:
                    problems.append(f"{where}/{name} frame {start + i}: NaN or inf in a valid frame")
        if "imu" in data:
            bad = ~data["frame_valid"] & data["imu_valid"]
            for i in np.flatnonzero(bad)[:3]:
                problems.append(f"{where}/imu_valid frame {start + i}: IMU window valid in an invalid frame")
        if "lidar" in data:
            problems += _check_lidar(where, data["lidar"], valid, start)
        for i in np.flatnonzero(valid):
            k, t, pose = start + i, float(data["time"][i]), data["pose"][i]
            if not (np.allclose(pose[3], [0, 0, 0, 1]) and is_rotation(pose[:3, :3])):
                problems.append(f"{where}/pose frame {k}: not an SE(3) matrix")
            elif last_pose is not None and np.linalg.norm(pose[:3, 3] - last_pose[:3, 3]) > max_step_m:
                step = np.linalg.norm(pose[:3, 3] - last_pose[:3, 3])
                problems.append(f"{where}/pose frame {k}: jumps {step:.1f} m from the previous valid frame "
                                f"(limit {max_step_m} m)")
            if last_time is not None and not t > last_time:
                problems.append(f"{where}/time frame {k}: {t:.9f} s is not after the previous valid frame "
                                f"({last_time:.9f} s)")
            last_time, last_pose = t, pose
    if complete:
        stored = seq.attrs.get("content_hash")
        if stored != sequence_hash(hashes):
            problems.append(f"{where}: content hash {str(stored)[:12]}… does not match the arrays "
                            f"({sequence_hash(hashes)[:12]}…): the data was modified or is corrupt")
    return problems


def _check_lidar(where: str, lidar: np.ndarray, valid: np.ndarray, start: int) -> list[str]:
    problems = []
    for i in np.flatnonzero(valid):
        img = lidar[i].astype(np.float32)
        filled = np.any(img[3:] != 0, axis=0)
        norm = np.sqrt((img[:3] ** 2).sum(axis=0))
        has = norm > 0
        if np.any(has & ~filled):
            problems.append(f"{where}/lidar frame {start + i}: normals on empty pixels")
        if np.any(np.abs(norm[has] - 1.0) > 5e-3):
            problems.append(f"{where}/lidar frame {start + i}: normals not unit length "
                            f"(max deviation {np.abs(norm[has] - 1.0).max():.3g})")
        facing = (img[:3] * img[3:]).sum(axis=0)
        if np.any(facing[has] > 1e-3 * np.sqrt((img[3:] ** 2).sum(axis=0))[has]):
            problems.append(f"{where}/lidar frame {start + i}: normals facing away from the sensor")
    return problems


__all__ = ["check_store", "FORMAT_VERSION"]
