"""Pairing a CARLA-Loc sequence's streams: frame files to their timestamps, then every stream to the LiDAR sweeps.

CARLA in synchronous mode stamps every sensor on one simulation clock, so each sweep takes the nearest camera,
radar and ground-truth sample within half the shorter of the two periods (`admbench.time_match`); a sweep
that lacks one of them is left out, and the count is reported.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from admbench.errors import InputError
from admbench.preprocess.readers.carla_loc.common_data import TownData
from admbench.preprocess.readers.carla_loc.keys import CarlaLocKeys
from admbench.time_match import match_nearest

#: the common_data.pkl key field of each stream's timestamps
_KEY_FIELD = {"lidar": "lidar", "rgb": "cam_left", "radar": "radar"}


def files_with_timestamps(name: str, files: dict[str, list[Path]], town: TownData, keys: CarlaLocKeys,
                          count_mismatch: str, lidar_dir: Path, wdir: Path,
                          warnings: list[str]) -> tuple[dict[str, list[Path]], dict[str, np.ndarray]]:
    """Each stream's files and timestamps, equally many: a count mismatch is an error, or trimmed ("trim")."""
    kept: dict[str, list[Path]] = {}
    times: dict[str, np.ndarray] = {}
    for stream, fl in files.items():
        t = town.stream_time[stream]
        folder = (lidar_dir if stream == "lidar" else fl[0].parent if fl else None)
        if len(fl) != len(t):
            msg = (f"{len(fl)} {stream} files but {len(t)} timestamps in common_data.pkl "
                   f"({getattr(keys, _KEY_FIELD[stream])}.{keys.timestamp})")
            if count_mismatch == "error" or min(len(fl), len(t)) == 0:
                raise InputError(msg + "; pass --count-mismatch trim to use the first min(files, timestamps)",
                                 path=folder or wdir)
            warnings.append(f"{name}: {msg}; trimmed to {min(len(fl), len(t))}")
        n = min(len(fl), len(t))
        kept[stream], times[stream] = fl[:n], t[:n]
    return kept, times


@dataclass
class LidarMatch:
    """The sweeps kept (those with a sample of every requested stream) and, per stream, the sample of each."""

    lidar_index: np.ndarray  #: index of each kept sweep among the LiDAR files
    times: np.ndarray  #: time of each kept sweep
    match: dict[str, np.ndarray]  #: per stream ("gt", "rgb", "radar"): sample index of each kept sweep
    dropped: int  #: sweeps left out


def _period(rate: float) -> float:
    return 1.0 / rate if rate > 0 else np.inf


def match_to_lidar(name: str, times: dict[str, np.ndarray], town: TownData, sensors: Sequence[str],
                   lidar_dir: Path, warnings: list[str]) -> LidarMatch:
    """Match camera, radar (where asked for) and ground truth to each sweep on the common clock."""
    lidar_t = times["lidar"]
    lidar_dt = _period(town.rates["lidar"])
    match = {}
    keep = np.ones(len(lidar_t), dtype=bool)
    for stream in [s for s in ("rgb", "radar") if s in sensors]:
        match[stream] = match_nearest(lidar_t, times[stream], 0.5 * min(lidar_dt, _period(town.rates[stream])))
        keep &= match[stream] >= 0
    match["gt"] = match_nearest(lidar_t, town.gt_time, 0.5 * min(lidar_dt, _period(town.rates["gt"])))
    keep &= match["gt"] >= 0
    if not keep.any():
        raise InputError("no LiDAR sweep has a matching sample of every requested stream on the common clock",
                         path=lidar_dir)
    dropped = int((~keep).sum())
    if dropped:
        warnings.append(f"{name}: {dropped} LiDAR sweeps without a matching "
                        f"{'/'.join(['gt'] + [s for s in match if s != 'gt'])} sample were left out")
    return LidarMatch(lidar_index=np.nonzero(keep)[0], times=lidar_t[keep],
                      match={s: m[keep] for s, m in match.items()}, dropped=dropped)
