"""Clock handling for CARLA-Loc: rates and order checks of timestamps on the common clock.

CARLA in synchronous mode stamps every sensor with the same simulation clock, so streams are matched
by nearest timestamp within half a sample period (`admbench.time_match`); nothing is interpolated across
sensors except the IMU, which the shared `admbench.preprocess.transforms.imu.imu_windows` resamples over each frame
interval.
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
