"""What a benchmark condition may know about the sequence it degrades: its name, length, times, LiDAR
projection, IMU.

Random draws are keyed by (seed, condition, sequence, frame) instead of drawn from one stream, so a frame is
degraded the same way whichever window (or method) reads it: the learned model and KISS-ICP see the same data.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np


def text_key(text: str) -> int:
    """A stable 32-bit integer for a name (Python's ``hash`` is salted per process)."""
    return zlib.crc32(str(text).encode("utf-8"))


@dataclass
class SequenceContext:
    """One sequence as a condition sees it; ``imu`` reads the whole sequence's IMU windows on demand."""

    sequence: str
    n_frames: int
    seed: int = 0
    times: np.ndarray | None = None
    lidar_params: dict[str, Any] = field(default_factory=dict)
    imu: Callable[[], np.ndarray] | None = None
    imu_valid: Callable[[], np.ndarray] | None = None

    def rng(self, condition: str, *keys: int | str) -> np.random.Generator:
        """The generator of one draw: the same (seed, condition, sequence, keys) always gives the same numbers."""
        parts = [int(self.seed), text_key(condition), text_key(self.sequence)]
        parts += [k if isinstance(k, int) else text_key(k) for k in keys]
        return np.random.default_rng(parts)


def context_of(view, seed: int, lidar_params: dict[str, Any] | None = None) -> SequenceContext:
    """The context of a store's `SequenceView` (arrays are read only when a condition asks for them)."""
    cache: dict[str, np.ndarray] = {}

    def reader(name: str) -> Callable[[], np.ndarray]:
        def read() -> np.ndarray:
            if name not in cache:
                cache[name] = view.read(name)
            return cache[name]
        return read

    times = view.read("time").astype(np.float64) if "time" in view else None
    return SequenceContext(view.name, len(view), int(seed), times, dict(lidar_params or {}),
                           imu=reader("imu") if "imu" in view else None,
                           imu_valid=reader("imu_valid") if "imu_valid" in view else None)
