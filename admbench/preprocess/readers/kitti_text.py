"""Strict checks of KITTI's small text files (poses, times.txt, OXTS packets) before pykitti reads them.

pykitti parses these with `float()` / `np.fromstring` and fails with a bare `ValueError` (or, for
OXTS, a namedtuple arity error) that names neither file nor line, and it passes `nan` through
silently. Each function here reads the file once, line by line (through `admbench.number_rows`), and
raises `InputError` naming the file and the 1-based line for the first wrong field count, non-number or
non-finite value.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from admbench.errors import InputError
from admbench.geometry.se3 import is_rotation
from admbench.number_rows import is_number, read_number_rows, read_times, text_lines
from admbench.store.check import MAX_STEP_M

#: Fields of one OXTS packet line (KITTI raw dataformat.txt): 25 floats then 5 integer flags / counts.
OXTS_FIELDS = 30
#: 0-based fields ax, ay, az, af, al, au, wx, wy, wz, wf, wl, wu, and the largest size accepted for them
#: (a car's IMU stays far below; beyond it a value is damaged, and it would overflow the float32 windows).
OXTS_MOTION_FIELDS = range(11, 23)
OXTS_MOTION_MAX = 1e4
#: Largest |R^T R - I| / |det R - 1| accepted in a ground-truth pose (KITTI's 9-digit poses reach ~1e-7).
POSE_ROTATION_ATOL = 1e-4
#: Largest ground-truth coordinate accepted (10 000 km: beyond it a pose is a damaged number, not a drive).
MAX_POSITION_M = 1e7
#: Largest time accepted in times.txt (seconds from the sequence start: about 30 years).
MAX_SECONDS = 1e9


def check_poses(path: str | Path) -> np.ndarray:
    """poses/NN.txt -> (N, 4, 4) float64; each line 12 finite numbers whose rotation is orthonormal."""
    rows = read_number_rows(path, 12, "a 3x4 pose")
    poses = np.zeros((len(rows), 4, 4))
    poses[:, :3, :] = rows.reshape(-1, 3, 4)
    poses[:, 3, 3] = 1.0
    far = np.flatnonzero(np.abs(poses[:, :3, 3]).max(axis=1) > MAX_POSITION_M)
    if far.size:
        raise InputError(f"position {np.abs(poses[far[0], :3, 3]).max():.3g} m is beyond {MAX_POSITION_M:g} m",
                         path=path, line=int(far[0]) + 1)
    steps = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)
    jump = np.flatnonzero(~(steps <= MAX_STEP_M))
    if jump.size:
        raise InputError(f"pose moves {steps[jump[0]]:.3g} m from the previous line (limit {MAX_STEP_M:g} m per "
                         "frame, as the store checker; lines out of order or a damaged number?)", path=path,
                         line=int(jump[0]) + 2)
    bad = np.flatnonzero(~is_rotation(poses[:, :3, :3], atol=POSE_ROTATION_ATOL))
    if bad.size:
        rot = poses[bad[0], :3, :3]
        dev = max(np.abs(rot.T @ rot - np.eye(3)).max(), abs(np.linalg.det(rot) - 1.0))
        raise InputError(f"rotation is not orthonormal (deviation {dev:.2g} > {POSE_ROTATION_ATOL:g})",
                         path=path, line=int(bad[0]) + 1)
    return poses


def check_times(path: str | Path) -> np.ndarray:
    """times.txt -> (N,) float64 seconds; one finite, non-negative number per line."""
    times = read_times(path)
    bad = np.flatnonzero((times < 0) | (times > MAX_SECONDS))
    if bad.size:
        raise InputError(f"time {times[bad[0]]} s is outside 0..{MAX_SECONDS:g} s", path=path, line=int(bad[0]) + 1)
    return times


def check_oxts_packet(path: str | Path) -> None:
    """One OXTS data/NNNNNNNNNN.txt: a single line of 30 finite numbers, the last five integers."""
    path = Path(path)
    lines = [line for line in text_lines(path) if line.strip()]
    if len(lines) != 1:
        raise InputError(f"{len(lines)} non-empty lines, expected one OXTS packet", path=path)
    fields = lines[0].split()
    if len(fields) != OXTS_FIELDS:
        raise InputError(f"{len(fields)} fields, expected {OXTS_FIELDS} (OXTS packet)", path=path, line=1)
    for j, field in enumerate(fields):
        if not is_number(field):
            raise InputError(f"field {j + 1} is not a number: {field[:40]!r}", path=path, line=1)
        value = float(field)
        if not np.isfinite(value):
            raise InputError(f"field {j + 1} is NaN or infinite", path=path, line=1)
        if j in OXTS_MOTION_FIELDS and abs(value) > OXTS_MOTION_MAX:
            raise InputError(f"field {j + 1} ({field[:40]}) is not a plausible acceleration (m/s^2) or rate "
                             f"(rad/s): more than {OXTS_MOTION_MAX:g} in size", path=path, line=1)
        if abs(value) > 1e9:
            raise InputError(f"field {j + 1} ({field[:40]}) is implausibly large (> 1e9)", path=path, line=1)
        if j >= OXTS_FIELDS - 5 and (value != int(value) or abs(value) > 2**31):
            raise InputError(f"field {j + 1} ({field[:40]}) must be an integer flag or count", path=path, line=1)


def check_oxts_folder(oxts_dir: str | Path) -> int:
    """Check every packet file in ``oxts_dir/data``; returns their count."""
    files = sorted(Path(oxts_dir, "data").glob("*.txt"))
    for f in files:
        check_oxts_packet(f)
    return len(files)
