"""The benchmark's output folder: admbench's own (marked ``benchmark``), resumable, never someone else's.

A folder that is not admbench's benchmark output (or that holds an input) is refused; one that is, is resumed
(finished cells are kept); ``overwrite`` empties it first through `remove_owned`. The tables of an earlier run
are removed before any cell is computed, so an interrupted run never leaves tables that look current. One
writer at a time: the folder's lock (the stores' `StoreLock`) is held from before anything is removed until the
tables are written, so a second run, or an ``overwrite`` of a folder in use, is refused naming the holder.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from admbench.errors import AdmbenchError
from admbench.output_paths import refuse_overlap
from admbench.ownership import (
    check_replaceable,
    output_kind,
    remove_owned,
    write_marker,
)
from admbench.store.lock import StoreLock

KIND = "benchmark"
TABLES = ("robustness.md", "robustness.tex", "robustness.csv", "robustness.json", "robustness_heatmap.png")


class BenchmarkFolderError(AdmbenchError):
    """A benchmark folder another run is writing."""


def prepare(out: Path, inputs: Iterable[Path | None], overwrite: bool = False) -> StoreLock:
    """Check, lock, (``overwrite``: empty) and mark ``out``; returns the held lock (release it when done)."""
    out = Path(out)
    inputs = [p for p in inputs if p is not None]
    refuse_overlap(out, inputs)            # never inside (or holding) a store, run, raw tree or predictions
    check_replaceable(out, KIND, inputs)   # raises for a folder that is not an (empty or) benchmark folder
    lock = StoreLock(out, writer="benchmark run", target="benchmark folder", error=BenchmarkFolderError)
    lock.check_free()                      # a live writer: refused before anything is removed
    if overwrite:
        remove_owned(out, KIND, inputs)
    lock.acquire()
    try:
        if output_kind(out) != KIND:
            write_marker(out, KIND)
        for name in TABLES:      # robustness.json last-written, first removed: present = a finished summary
            (out / name).unlink(missing_ok=True)
    except BaseException:
        lock.release()
        raise
    return lock
