"""Read and write trajectories: KITTI 12-number files, TUM files, KITTI `poses/` folders.

Every line is validated (field count, finite numbers, orthonormal rotation) so that a bad file
fails with an `InputError` naming the file and line instead of producing meaningless metrics.
Ground truth goes through `load_ground_truth(path)`, the one place that decides how a path is read.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import chain
from pathlib import Path

import numpy as np

from admbench.atomic import write_text_atomic
from admbench.errors import InputError
from admbench.geometry.se3 import is_rotation, make_pose
from admbench.output_paths import check_name

#: Largest |R^T R - I| / |det R - 1| accepted; real estimates (ORB-SLAM2, 9 decimals) reach ~1e-7.
ROTATION_ATOL = 1e-4
#: Farthest a pose may lie from the origin (m): no drive reaches 1,000 km; a file beyond it is damaged or scaled
#: wrongly (its scores would overflow to inf).
MAX_POSITION_M = 1e6
#: TUM quaternions must have unit norm to this tolerance before they are normalised.
QUATERNION_ATOL = 1e-3


@dataclass(frozen=True)
class Trajectory:
    """Poses (N, 4, 4) T_world_body with optional timestamps (N,) in seconds, and where they came from."""

    poses: np.ndarray
    timestamps: np.ndarray | None = None
    path: Path | None = None

    def __len__(self) -> int:
        return len(self.poses)


def _numbers(path: Path, expected: int, skip_first_column_comment: bool = False) -> tuple[list[int], np.ndarray]:
    """The non-empty lines of ``path`` as float rows of ``expected`` numbers (n, expected), with their 1-based
    line numbers; the first bad line (in file order) is the error, as when each line is checked in turn."""
    if not path.is_file():
        raise InputError("file not found", path=path)
    linenos: list[int] = []
    rows: list[list[str]] = []
    miscounted = None
    with open(path, encoding="utf-8", errors="replace") as handle:
        for lineno, raw in enumerate(handle, start=1):
            text = raw.strip()
            if not text or (skip_first_column_comment and text.startswith("#")):
                continue
            fields = text.replace(",", " ").split()
            if len(fields) != expected:
                miscounted = (lineno, len(fields))
                break
            linenos.append(lineno)
            rows.append(fields)
    values = _floats(path, linenos, rows, expected)   # a bad number above a miscounted line comes first
    if miscounted is not None:
        raise InputError(f"{miscounted[1]} numbers, expected {expected}", path=path, line=miscounted[0])
    if not rows:
        raise InputError("no poses in file", path=path)
    return linenos, values


def _floats(path: Path, linenos: list[int], rows: list[list[str]], expected: int) -> np.ndarray:
    """Every row's fields through Python's float() in one go (a numpy array per line cost most of a read)."""
    try:
        values = np.fromiter(map(float, chain.from_iterable(rows)), dtype=np.float64, count=len(rows) * expected)
        values = values.reshape(len(rows), expected)
    except ValueError:
        values = None
    if values is not None and np.isfinite(values).all():
        return values
    for lineno, fields in zip(linenos, rows):   # only for the error: the first bad line, in file order
        try:
            line = np.array([float(f) for f in fields])
        except ValueError as exc:
            raise InputError(f"not a number ({exc})", path=path, line=lineno) from None
        if not np.all(np.isfinite(line)):
            raise InputError("NaN or infinite value", path=path, line=lineno)
    raise AssertionError("unreachable: a row failed as a whole but no line fails")  # pragma: no cover


def _check_rotations(rotations: np.ndarray, linenos: list[int], path: Path) -> None:
    bad = np.flatnonzero(~is_rotation(rotations, atol=ROTATION_ATOL))
    if bad.size:
        rot = rotations[bad[0]]
        dev = max(np.abs(rot.T @ rot - np.eye(3)).max(), abs(np.linalg.det(rot) - 1.0))
        raise InputError(f"rotation is not orthonormal (deviation {dev:.2g} > {ROTATION_ATOL:g})",
                         path=path, line=linenos[bad[0]])


def _check_positions(positions: np.ndarray, linenos: list[int], path: Path, bounded: bool) -> None:
    if not bounded:
        return
    far = np.flatnonzero(np.abs(positions).max(axis=1) > MAX_POSITION_M)
    if far.size:
        raise InputError(f"position {np.abs(positions[far[0]]).max():.3g} m from the origin, beyond the "
                         f"{MAX_POSITION_M:g} m a trajectory may reach (a damaged file or wrong units)",
                         path=path, line=linenos[far[0]])


def read_kitti(path: str | Path, bounded: bool = True) -> Trajectory:
    """A KITTI pose file: one row-major 3x4 [R|t] (12 numbers) per line. ``bounded``: positions beyond
    `MAX_POSITION_M` are an error naming the line (off for a model's own predictions, which are scored)."""
    path = Path(path)
    linenos, values = _numbers(path, 12)
    mats = values.reshape(-1, 3, 4)
    _check_rotations(mats[:, :, :3], linenos, path)
    _check_positions(mats[:, :, 3], linenos, path, bounded)
    return Trajectory(make_pose(mats[:, :, :3], mats[:, :, 3]), None, path)


def read_tum(path: str | Path, bounded: bool = True) -> Trajectory:
    """A TUM file: `timestamp tx ty tz qx qy qz qw` per line ('#' comments allowed); ``bounded`` as `read_kitti`."""
    path = Path(path)
    linenos, data = _numbers(path, 8, skip_first_column_comment=True)
    _check_positions(data[:, 1:4], linenos, path, bounded)
    quats = data[:, 4:8]
    norms = np.linalg.norm(quats, axis=1)
    bad = np.flatnonzero(np.abs(norms - 1.0) > QUATERNION_ATOL)
    if bad.size:
        raise InputError(f"quaternion norm {norms[bad[0]]:.6g} is not 1", path=path, line=linenos[bad[0]])
    from scipy.spatial.transform import Rotation  # scipy.spatial for TUM files only (KITTI files need none)

    rotations = Rotation.from_quat(quats / norms[:, None]).as_matrix()  # scipy order: x, y, z, w
    stamps = data[:, 0]
    back = np.flatnonzero(np.diff(stamps) <= 0)
    if back.size:
        raise InputError("timestamps are not strictly increasing", path=path, line=linenos[back[0] + 1])
    return Trajectory(make_pose(rotations, data[:, 1:4]), stamps, path)


def read_trajectory(path: str | Path, bounded: bool = True) -> Trajectory:
    """KITTI or TUM, decided by the first data line's field count (12 vs 8); ``bounded`` as `read_kitti`."""
    path = Path(path)
    if not path.is_file():
        raise InputError("file not found", path=path)
    with open(path, encoding="utf-8", errors="replace") as handle:
        for raw in handle:
            text = raw.strip()
            if text and not text.startswith("#"):
                tum = len(text.replace(",", " ").split()) == 8
                return read_tum(path, bounded) if tum else read_kitti(path, bounded)
    raise InputError("no poses in file", path=path)


def write_kitti(path: str | Path, poses: np.ndarray) -> None:
    """Write (N, 4, 4) poses as KITTI 12-number lines (full float64 precision), atomically."""
    poses = np.asarray(poses, dtype=np.float64)
    if poses.ndim != 3 or poses.shape[1:] != (4, 4):
        raise ValueError(f"poses must be (N, 4, 4), got {poses.shape}")
    rows = poses[:, :3, :].reshape(len(poses), 12)
    write_text_atomic(Path(path), "".join(" ".join(f"{v:.12e}" for v in row) + "\n" for row in rows))


def write_tum(path: str | Path, poses: np.ndarray, timestamps: np.ndarray) -> None:
    """Write (N, 4, 4) poses with (N,) timestamps as TUM lines, atomically."""
    poses = np.asarray(poses, dtype=np.float64)
    stamps = np.asarray(timestamps, dtype=np.float64)
    if len(stamps) != len(poses):
        raise ValueError(f"{len(stamps)} timestamps for {len(poses)} poses")
    from scipy.spatial.transform import Rotation

    quats = Rotation.from_matrix(poses[:, :3, :3]).as_quat()
    lines = [" ".join(f"{v:.12e}" for v in (s, *p[:3, 3], *q)) + "\n" for s, p, q in zip(stamps, poses, quats)]
    write_text_atomic(Path(path), "".join(lines))


def load_ground_truth(path: str | Path) -> dict[str, Trajectory]:
    """Ground truth by sequence name, from a KITTI `poses/` folder (`NN.txt`), one pose file, or an admbench store.

    Files in subfolders are named by their relative path, so `Town05/FoggyNoon/dynamic.txt` is the
    sequence `Town05/FoggyNoon/dynamic`.
    """
    path = Path(path)
    if (path / "zarr.json").is_file():
        return _ground_truth_from_store(path)
    if path.is_dir():
        files = sorted(p for p in path.rglob("*.txt") if p.is_file() and not p.name.startswith("."))
        if not files:
            raise InputError("no ground-truth pose files (*.txt) in folder", path=path)
        return {p.relative_to(path).with_suffix("").as_posix(): read_trajectory(p) for p in files}
    if path.is_file():
        return {path.stem: read_trajectory(path)}
    raise InputError("ground truth not found", path=path)


def _ground_truth_from_store(path: Path) -> dict[str, Trajectory]:
    """Ground-truth poses (and frame times) of every sequence of an admbench store."""
    from admbench.store import open_store

    store = open_store(path)
    out = {}
    for name in store.sequences():
        view = store[name]
        poses = view.read("pose")
        stamps = view.read("time") if "time" in view else None
        bad = ~np.isfinite(poses).all(axis=(1, 2))
        if bad.any():
            raise InputError(f"sequence {name} has {int(bad.sum())} frames without a ground-truth pose (marked "
                             "invalid when the store was built); score it against a pose file instead",
                             path=path, frame=int(np.argmax(bad)))
        out[name] = Trajectory(poses=poses, timestamps=stamps, path=path)
    return out


def prediction_file(folder: str | Path, sequence: str) -> Path:
    """The prediction file of ``sequence`` in ``folder``: `<sequence>.txt` (a `/` in a name maps to a subfolder).

    The name is checked first (`output_paths.check_name`): `../x` or `/x` never becomes a path."""
    return Path(folder) / f"{check_name(sequence)}.txt"


def load_predictions(folder: str | Path, sequences: list[str], bounded: bool = True) -> dict[str, Trajectory]:
    """One file per sequence, named like it; a missing one is an error naming the expected path. ``bounded``
    as `read_kitti` (off for an admbench prediction folder: a diverged model is scored and flagged)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError("prediction folder not found", path=folder)
    out = {}
    for seq in sequences:
        file = prediction_file(folder, seq)
        if not file.is_file():
            raise InputError(f"missing prediction for sequence {seq}", path=file)
        out[seq] = read_trajectory(file, bounded)
    return out
