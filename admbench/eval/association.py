"""Pair predicted poses with ground-truth poses: by timestamp where both have them, else frame by frame.

A TUM estimate often has fewer poses than its ground truth (dropped frames, a late start) or slightly
different stamps; `evo_ape tum` pairs them by nearest timestamp within `max_diff` seconds, and so does
this module, with evo's own matcher so that the pairs are the ones evo would use. Without timestamps on
both sides (KITTI files) the n-th prediction is the n-th ground-truth pose, as in the KITTI devkit, and
the lengths must agree.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from admbench.errors import InputError
from admbench.eval.trajectory_io import Trajectory

#: evo's default for `evo_ape tum` / `evo_rpe tum` (seconds).
DEFAULT_MAX_DIFF_S = 0.01


@dataclass(frozen=True)
class Matched:
    """Equal-length prediction and ground truth, and how they were paired."""

    pred: Trajectory
    gt: Trajectory
    method: str              # "timestamps" or "index"
    unmatched_pred: int      # prediction poses left without a ground-truth partner
    unmatched_gt: int


def _trajectory(value) -> Trajectory:
    return value if isinstance(value, Trajectory) else Trajectory(np.asarray(value, dtype=np.float64))


def match(pred, gt, *, max_diff_s: float = DEFAULT_MAX_DIFF_S, offset_s: float = 0.0, name: str = "") -> Matched:
    """Pair `pred` with `gt` (arrays (N, 4, 4) or `Trajectory`); errors name the prediction file.

    `offset_s` is added to the prediction's stamps for the pairing only (evo's `--t_offset`)."""
    p, g = _trajectory(pred), _trajectory(gt)
    where = p.path or f"prediction {name}".strip()
    if p.timestamps is None or g.timestamps is None:
        if len(p) != len(g):
            raise InputError(f"prediction has {len(p)} poses but ground truth {g.path or name} has {len(g)} "
                             "(without timestamps on both sides poses are paired frame by frame)",
                             path=where, line=min(len(p), len(g)) + 1)
        return Matched(p, g, "index", 0, 0)
    if not max_diff_s > 0:
        raise ValueError(f"max_diff_s must be positive, got {max_diff_s}")
    from evo.core.sync import matching_time_indices  # evo (and scipy) only where there are stamps to pair

    # As evo's associate_trajectories(gt, pred): walk the shorter one (the prediction on a tie) and take each
    # stamp's nearest partner in the other.
    if len(p) > len(g):
        ig, ip = matching_time_indices(g.timestamps, p.timestamps, max_diff_s, offset_s)
    else:
        ip, ig = matching_time_indices(p.timestamps, g.timestamps, max_diff_s, -offset_s)
    ip, ig = np.asarray(ip, dtype=int), np.asarray(ig, dtype=int)
    if len(ip) < 2:
        raise InputError(f"only {len(ip)} of {len(p)} poses have a ground-truth pose within {max_diff_s:g} s "
                         f"(prediction stamps {p.timestamps[0]:.3f}..{p.timestamps[-1]:.3f} s"
                         f"{f' with offset {offset_s:+g} s' if offset_s else ''}, ground truth "
                         f"{g.timestamps[0]:.3f}..{g.timestamps[-1]:.3f} s)", path=where)
    return Matched(Trajectory(p.poses[ip], p.timestamps[ip], p.path), Trajectory(g.poses[ig], g.timestamps[ig], g.path),
                   "timestamps", len(p) - len(ip), len(g) - len(ig))
