"""Timestamps for KITTI-format pose files, which carry none: `--gt-times` / `--est-times`.

A KITTI pose file pairs with its ground truth by line number; a TUM estimate with dropped poses can
only be paired by time. KITTI keeps each sequence's frame times beside its poses
(`sequences/NN/times.txt`, one time in seconds per line), so eval takes that file (one sequence) or a
folder holding it per sequence (`NN.txt`, `NN/times.txt` or `sequences/NN/times.txt`) and stamps the
poses with it; pairing then follows the stamps as for TUM files and stores.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from admbench import number_rows
from admbench.errors import InputError
from admbench.eval.trajectory_io import Trajectory


def times_file(given: str | Path, sequence: str, single: bool) -> Path:
    """The times file of ``sequence`` under ``given`` (a file serves a lone sequence only)."""
    given = Path(given)
    if given.is_file():
        if not single:
            raise InputError("one times file for several sequences: give a folder with one per sequence "
                             f"(<seq>.txt or <seq>/times.txt); sequence {sequence!r} has none", path=given)
        return given
    for candidate in (given / f"{sequence}.txt", given / sequence / "times.txt",
                      given / "sequences" / sequence / "times.txt"):
        if candidate.is_file():
            return candidate
    if given.is_dir():
        raise InputError(f"no times for sequence {sequence!r} ({sequence}.txt, {sequence}/times.txt or "
                         f"sequences/{sequence}/times.txt)", path=given)
    raise InputError("times file or folder not found", path=given)


def read_times(path: Path) -> np.ndarray:
    """One finite time in seconds per line (`admbench.number_rows.read_times`), strictly increasing."""
    times = number_rows.read_times(path)
    back = np.flatnonzero(np.diff(times) <= 0)
    if back.size:
        raise InputError("times are not strictly increasing", path=path, frame=int(back[0]) + 1)
    return times


def with_times(trajectories: dict[str, Trajectory], given: str | Path | None, option: str) -> dict[str, Trajectory]:
    """``trajectories`` stamped from ``given`` (unchanged when None); each count must match its poses."""
    if given is None:
        return trajectories
    out = {}
    for name, traj in trajectories.items():
        path = times_file(given, name, single=len(trajectories) == 1)
        if traj.timestamps is not None:
            raise InputError(f"{option}: sequence {name!r} already has timestamps (a TUM file or a store)",
                             path=traj.path or path)
        times = read_times(path)
        if len(times) != len(traj):
            raise InputError(f"{option}: {len(times)} times for {len(traj)} poses of sequence {name!r}"
                             + (f" ({traj.path})" if traj.path else ""), path=path)
        out[name] = replace(traj, timestamps=times)
    return out
