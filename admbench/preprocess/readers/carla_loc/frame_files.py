"""The per-frame files of a CARLA-Loc sequence: their order, and LiDAR / radar frames read and converted.

Frames are numbered by the first integer in their file name (the CARLA-Loc scripts' rule); a scan or a radar
frame is checked for shape and finite values and turned right-handed on read (`conventions`).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from admbench.errors import InputError
from admbench.preprocess.readers.carla_loc.conventions import radar_to_right_handed, vectors_to_right_handed
from admbench.preprocess.readers.image_header import image_size
from admbench.preprocess.readers.safe_pickle import safe_load


def sorted_frame_files(folder: Path, suffixes: Sequence[str]) -> list[Path]:
    """Files of ``folder`` ordered by the first integer in the name (the CARLA-Loc scripts' rule)."""
    numbered = []
    for p in folder.iterdir():
        if p.is_file() and p.suffix.lower() in suffixes:
            m = re.search(r"\d+", p.name)
            if m:
                numbered.append((int(m.group()), p))
    numbered.sort(key=lambda t: t[0])
    for (a, pa), (b, pb) in zip(numbered, numbered[1:]):
        if a == b:
            raise InputError(f"two frame files share the number {a}: {pa.name} and {pb.name}", path=folder)
    return [p for _, p in numbered]


def child_dirs(folder: Path) -> str:
    names = sorted(p.name for p in folder.iterdir() if p.is_dir()) if folder.is_dir() else []
    return ", ".join(names) or "none"


def _frame_array(path: Path, frame: int, what: str, cols: tuple[int, ...], expected: str) -> np.ndarray:
    """One pickled (N, cols) float frame, checked: shape and finiteness, with the file and frame on error."""
    a = safe_load(path)
    if not isinstance(a, np.ndarray) or a.ndim != 2 or a.shape[1] not in cols:
        shape = a.shape if isinstance(a, np.ndarray) else type(a).__name__
        raise InputError(f"{what} has shape {shape}, expected {expected}", path=path, frame=frame)
    a = a.astype(np.float32)
    if not np.isfinite(a).all():
        raise InputError(f"{what} has non-finite values", path=path, frame=frame)
    return a


def lidar_points(path: Path, input_handedness: str, frame: int) -> np.ndarray:
    a = _frame_array(path, frame, "LiDAR scan", (3, 4), "(N, 4) x, y, z, intensity (or (N, 3))")
    return vectors_to_right_handed(a) if input_handedness == "left" else a


def radar_detections(path: Path, input_handedness: str, frame: int) -> np.ndarray:
    a = safe_load(path)
    if isinstance(a, np.ndarray) and a.size == 0:
        return np.zeros((0, 4), np.float32)
    a = _frame_array(path, frame, "radar frame", (4,), "(M, 4) velocity, azimuth, altitude, depth")
    return radar_to_right_handed(a) if input_handedness == "left" else a


def typical_image_size(files: Sequence[Path], samples: int = 5) -> tuple[int, int] | None:
    """The median header size of a few images spread over the sequence (headers only, nothing decoded)."""
    if not files:
        return None
    picks = sorted({int(round(i)) for i in np.linspace(0, len(files) - 1, min(samples, len(files)))})
    sizes = [s for s in (image_size(files[i]) for i in picks) if s is not None]
    if not sizes:
        return None
    w, h = np.median(np.asarray(sizes), axis=0)
    return int(w), int(h)
