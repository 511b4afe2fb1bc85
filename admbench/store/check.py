"""`admbench inspect --check`: verify a store end to end, one precise message per problem.

Checks the format version and completeness, that every sequence has its arrays (none missing,
every shard file present) with the shapes and dtypes of the schema, that every block decodes
and matches the hash recorded when it was written, no NaN/inf in valid frames, unit-length
sensor-facing normals, increasing times, proper SE(3) poses without jumps, and finite statistics.
A damaged block is reported as a problem of its array and shard, never as a traceback.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from admbench.geometry.se3 import is_rotation
from admbench.store import integrity
from admbench.store.format import DEFAULT_SHARD_FRAMES, FORMAT_VERSION, PROGRESS_FILE, StoreError
from admbench.store.hashing import array_hash, block_hash, sequence_hash
from admbench.store.reader import SequenceView, metadata_problem, open_store
from admbench.store.schema import DTYPES, SENSOR_ARRAYS, VALID_ARRAY, expected_shapes

#: Largest plausible translation between consecutive frames (m); 10 m at 10 Hz is 360 km/h.
MAX_STEP_M = 10.0
#: data array -> its validity array
_VALIDITY = {SENSOR_ARRAYS[s]: VALID_ARRAY[s] for s in SENSOR_ARRAYS}


def check_store(path: str | Path, max_step_m: float = MAX_STEP_M) -> list[str]:
    """All problems found in the store at `path` (empty list: the store is sound)."""
    path = Path(path)
    try:
        store = open_store(path, allow_incomplete=True, verify=False)
    except StoreError as exc:
        return [str(exc)]
    problems: list[str] = []
    if not store.complete:
        problems.append(f"{path}: incomplete store (complete=false); re-run the preprocess command to finish it")
    if (path / PROGRESS_FILE).exists() and store.complete:
        problems.append(f"{path}: complete store still holds its progress journal {PROGRESS_FILE}")
    shapes = expected_shapes(store.attrs.get("params", {}))
    block = int(store.attrs.get("shard_frames", DEFAULT_SHARD_FRAMES))
    listed = store.attrs.get("sequences", [])
    if not listed:
        problems.append(f"{path}: no sequences")
    for name in listed:
        if name not in store.root:
            problems.append(f"{path}: sequence {name!r} is listed but has no group")
            continue
        problems += _check_sequence(path, store[name], shapes, block, max_step_m, store.complete)
    for stream, stats in store.statistics.items():
        for key in ("mean", "std"):
            if not np.all(np.isfinite(stats.get(key, [np.nan]))):
                problems.append(f"{path}: statistics of {stream}: {key} is not finite")
    if store.complete and not store.statistics:
        problems.append(f"{path}: complete store without statistics")
    if store.complete:
        problem = metadata_problem(store)
        if problem:
            problems.append(f"{path}: {problem}")
    return problems


def _check_sequence(path: Path, seq: SequenceView, shapes: dict[str, tuple[int, ...]], block: int,
                    max_step_m: float, complete: bool) -> list[str]:
    where = seq.name
    problems: list[str] = []
    n = len(seq)
    for name in integrity.missing_arrays(seq.attrs.get("arrays", []), seq.arrays):
        problems.append(f"sequence {where}, array {name}: missing (its zarr.json is gone)")
    for name in ("time", "pose", "frame_valid"):
        if name not in seq.arrays and name not in seq.attrs.get("arrays", []):
            problems.append(f"{where}: missing array {name!r}")
    # the IMU's validity is part of its data (frame 0 has no window); other sensors' default to all valid
    if "imu" in seq.arrays and "imu_valid" not in seq.arrays and "imu_valid" not in seq.attrs.get("arrays", []):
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
    missing = {name: set(integrity.missing_shards(path, where, arr, n, block)) for name, arr in seq.arrays.items()}
    for name, gone in sorted(missing.items()):
        for index in sorted(gone)[:5]:
            problems.append(f"{integrity.where(where, name, index, block, n)}: shard file missing")
    recorded = seq.attrs.get("block_hashes", {})
    block_hashes = []
    last_time, last_pose = None, None
    for index, start in enumerate(range(0, n, block)):
        data, hashes = {}, {}
        for name, arr in sorted(seq.arrays.items()):
            if index in missing[name]:
                continue
            try:
                values = integrity.read_block(arr, index, block, n)
            except (PermissionError, ValueError) as exc:
                problems.append(f"{integrity.where(where, name, index, block, n)}: {exc}")
                continue
            expected = recorded.get(name, [])
            if complete:
                why = integrity.hash_problem(values, expected[index] if index < len(expected) else None)
                if why:
                    problems.append(f"{integrity.where(where, name, index, block, n)}: {why}")
            data[name] = values
            hashes[name] = array_hash(values)
        block_hashes.append(block_hash(hashes))
        if not {"time", "pose", "frame_valid"} <= set(data):
            continue
        valid = data["frame_valid"]
        for name, values in data.items():
            if values.dtype.kind == "f":
                ok = valid & data[_VALIDITY[name]] if _VALIDITY.get(name) in data else valid
                bad = ~np.isfinite(values.reshape(len(values), -1)).all(axis=1) & ok
                for i in np.flatnonzero(bad)[:3]:
                    problems.append(f"{where}/{name} frame {start + i}: NaN or inf in a valid frame")
        for valid_name in _VALIDITY.values():
            if valid_name in data:
                bad = ~valid & data[valid_name]
                for i in np.flatnonzero(bad)[:3]:
                    problems.append(f"{where}/{valid_name} frame {start + i}: sensor valid in an invalid frame")
        if "lidar" in data:
            lidar_ok = valid & data["lidar_valid"] if "lidar_valid" in data else valid
            problems += _check_lidar(where, data["lidar"], lidar_ok, start)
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
    if complete and not any(p.startswith(f"sequence {where},") for p in problems):
        stored = seq.attrs.get("content_hash")
        if stored != sequence_hash(block_hashes):
            problems.append(f"{where}: content hash {str(stored)[:12]}… does not match the arrays "
                            f"({sequence_hash(block_hashes)[:12]}…): the data was modified or is corrupt")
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
