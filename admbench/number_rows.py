"""Strict reading of small text files of numbers (KITTI poses, frame times), naming file and line on errors.

`float()` and `np.loadtxt` fail with a bare `ValueError` that names neither file nor line, and pass `nan`
through; here a file is read once, line by line, and the first wrong field count, non-number or
non-finite value is an `InputError` naming the file and its 1-based line. Preprocessing and eval both
read frame times through `read_times`, so a times file is accepted or refused the same way by either.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from admbench.errors import InputError


def text_lines(path: Path) -> list[str]:
    """The file's lines; not UTF-8 is an error naming the byte."""
    try:
        return path.read_bytes().decode("utf-8").splitlines()
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text (byte {exc.start})", path=path) from None


def is_number(text: str) -> bool:
    """True where `float` reads ``text``."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_number_rows(path: str | Path, expected: int, what: str) -> np.ndarray:
    """Every line of ``path`` as ``expected`` finite float64 numbers -> (lines, expected); no blank lines inside."""
    path = Path(path)
    lines = text_lines(path)
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines:
        raise InputError(f"empty file (no {what})", path=path)
    out = np.empty((len(lines), expected), dtype=np.float64)
    for i, line in enumerate(lines):
        fields = line.split()
        if len(fields) != expected:
            raise InputError(f"{len(fields)} numbers, expected {expected} ({what})", path=path, line=i + 1)
        try:
            out[i] = [float(f) for f in fields]
        except ValueError:
            bad = next(f for f in fields if not is_number(f))
            raise InputError(f"not a number: {bad[:40]!r} ({what})", path=path, line=i + 1) from None
        if not np.isfinite(out[i]).all():
            raise InputError(f"NaN or infinite value ({what})", path=path, line=i + 1)
    return out


def read_times(path: str | Path) -> np.ndarray:
    """A frame-times file (KITTI ``times.txt``) -> (N,) float64 seconds: one finite number per line."""
    return read_number_rows(path, 1, "a time in seconds")[:, 0]
