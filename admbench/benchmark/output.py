"""The benchmark's output folder: admbench's own (marked ``benchmark``), resumable, never someone else's.

A folder that is not admbench's benchmark output (or that holds an input) is refused; one that is, is resumed
(finished cells are kept); ``overwrite`` empties it first through `remove_owned`. The tables of an earlier run
are removed before any cell is computed, so an interrupted run never leaves tables that look current.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable

from admbench.ownership import (
    check_replaceable,
    output_kind,
    remove_owned,
    write_marker,
)

KIND = "benchmark"
TABLES = ("robustness.md", "robustness.tex", "robustness.csv", "robustness.json", "robustness_heatmap.png")


def prepare(out: Path, inputs: Iterable[Path | None], overwrite: bool = False) -> Path:
    out = Path(out)
    inputs = [p for p in inputs if p is not None]
    if overwrite:
        remove_owned(out, KIND, inputs)
    else:
        check_replaceable(out, KIND, inputs)   # raises for a folder that is not an (empty or) benchmark folder
    out.mkdir(parents=True, exist_ok=True)
    if output_kind(out) != KIND:
        write_marker(out, KIND)
    for name in TABLES:      # robustness.json last-written, first removed: present = a finished summary
        (out / name).unlink(missing_ok=True)
    return out
