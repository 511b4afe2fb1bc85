"""Clock handling for CARLA-Loc: rates from timestamps, matching on the common clock, IMU windows.

CARLA in synchronous mode stamps every sensor with the same simulation clock, so streams are matched
by nearest timestamp within half a sample period; nothing is interpolated across sensors except the
IMU, which is resampled at N instants spanning each frame interval.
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


def imu_window(imu_time: np.ndarray, imu_data: np.ndarray, t0: float, t1: float, n: int = 16,
               max_gap: float | None = None) -> tuple[np.ndarray, bool]:
    """Linearly resample (N, C) IMU data at ``n`` instants spanning [t0, t1].

    Returns the (n, C) float32 window and whether the raw IMU covers it (inside the recorded span and
    no gap longer than ``max_gap`` seconds, default 3 median periods). Uncovered windows are zeros.
    """
    out = np.zeros((n, imu_data.shape[1]), dtype=np.float32)
    if len(imu_time) < 2 or not (t1 > t0) or t0 < imu_time[0] or t1 > imu_time[-1]:
        return out, False
    if max_gap is None:
        max_gap = 3.0 / estimate_rate(imu_time)
    lo = max(int(np.searchsorted(imu_time, t0, side="right")) - 1, 0)
    hi = min(int(np.searchsorted(imu_time, t1, side="left")), len(imu_time) - 1)
    if np.any(np.diff(imu_time[lo:hi + 1]) > max_gap):
        return out, False
    ts = np.linspace(t0, t1, n)
    for c in range(imu_data.shape[1]):
        out[:, c] = np.interp(ts, imu_time, imu_data[:, c])
    return out, True
