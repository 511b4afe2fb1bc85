"""Clock handling for CARLA-Loc: rates from timestamps and matching on the common clock.

CARLA in synchronous mode stamps every sensor with the same simulation clock, so streams are matched
by nearest timestamp within half a sample period; nothing is interpolated across sensors except the
IMU, which the shared `admbench.preprocess.imu.imu_windows` resamples over each frame interval.
"""

from __future__ import annotations

import numpy as np


def estimate_rate(t: np.ndarray) -> float:
    """Sensor rate (Hz) as 1 / median(diff(t)); 0 for fewer than two samples."""
    if len(t) < 2:
        return 0.0
    dt = float(np.median(np.diff(t)))
    return 1.0 / dt if dt > 0 else 0.0


def first_non_increasing(t: np.ndarray) -> int | None:
    """Index of the first sample whose time does not increase, or None."""
    bad = np.nonzero(np.diff(t) <= 0)[0]
    return int(bad[0]) + 1 if bad.size else None


def match_nearest(query: np.ndarray, t: np.ndarray, tol: float) -> np.ndarray:
    """Index into sorted ``t`` of the sample nearest each query time, -1 where none is within ``tol``."""
    if len(t) == 0:
        return np.full(len(query), -1, dtype=np.int64)
    right = np.clip(np.searchsorted(t, query), 0, len(t) - 1)
    left = np.clip(right - 1, 0, len(t) - 1)
    pick = np.where(np.abs(t[left] - query) <= np.abs(t[right] - query), left, right)
    return np.where(np.abs(t[pick] - query) <= tol, pick, -1).astype(np.int64)
