"""Helpers shared by the dataset writers: named seeded streams, all-or-nothing output folders."""

from __future__ import annotations

import shutil
import zlib
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from admbench.errors import InputError


def stream(seed: int, *names) -> np.random.Generator:
    """An independent generator per (seed, purpose, ...), stable across runs and Python versions."""
    keys = [int(seed) & 0xFFFFFFFF] + [zlib.crc32(str(n).encode()) for n in names]
    return np.random.default_rng(np.random.SeedSequence(keys))


@contextmanager
def staged_output(out_dir: Path, overwrite: bool = False):
    """Write into OUT.partial and move it to OUT only when everything succeeded.

    An interrupted or failed run leaves no OUT that looks complete.
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and any(out_dir.iterdir()):
        if not overwrite:
            raise InputError("output folder exists and is not empty (use --overwrite, or overwrite=True, to replace it)", path=out_dir)
    stage = out_dir.with_name(out_dir.name + ".partial")
    if stage.exists():
        shutil.rmtree(stage)
    stage.mkdir(parents=True)
    try:
        yield stage
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    if out_dir.exists():
        shutil.rmtree(out_dir)
    stage.rename(out_dir)


def rotate(points: np.ndarray, R: np.ndarray) -> np.ndarray:
    """points (N, 3) @ R.T as an einsum: numpy's BLAS path for this shape is 10-100x slower when its
    threads compete for the cores, and its last bits depend on the machine's BLAS kernel."""
    return np.einsum("ij,kj->ik", points, R)


def write_text(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
