"""Where each CARLA-Loc stream lives (keys in common_data.pkl, folder names), and how to describe a layout.

No public code documents some of these names (ground truth, radar), so every one is configurable; the
defaults are what ``admbench synth carla-loc`` writes. Errors about a missing key list the keys that exist
(`describe_keys`) and the CLI option that maps the field (`CarlaLocKeys.option`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from admbench.errors import ConfigError


@dataclass(frozen=True)
class CarlaLocKeys:
    """Where each stream lives: keys in common_data.pkl and folder names. CLI: ``--key FIELD=NAME``."""

    imu: str = "imu"
    imu_acc: str = "acc"
    imu_gyro: str = "gyro"
    lidar: str = "lidar"
    cam_left: str = "cam_left"
    radar: str = "radar"
    gt: str = "gt"
    gt_location: str = "location"
    gt_rotation: str = "rotation"
    timestamp: str = "timestamp"
    lidar_dir: str = "lidar"
    radar_dir: str = "radar"
    camera_dir: str = "stereo_l"

    #: the dedicated CLI option of each field (others: --key FIELD=NAME)
    OPTIONS = {"imu": "--imu-key", "lidar": "--lidar-key", "cam_left": "--cam-key", "radar": "--radar-key",
               "gt": "--gt-key", "lidar_dir": "--lidar-dir", "radar_dir": "--radar-dir",
               "camera_dir": "--camera-dir"}

    @classmethod
    def from_mapping(cls, mapping: dict[str, str]) -> CarlaLocKeys:
        names = {f.name for f in fields(cls)}
        bad = sorted(set(mapping) - names)
        if bad:
            raise ConfigError(f"unknown CARLA-Loc key field(s) {', '.join(bad)}; known: {', '.join(sorted(names))}")
        return cls(**mapping)

    def option(self, name: str) -> str:
        return f"{self.OPTIONS[name]} NAME" if name in self.OPTIONS else f"--key {name}=NAME"


def describe_keys(obj: Any, depth: int = 0) -> str:
    """Nested keys with shapes and dtypes, e.g. ``imu{acc(1000,3)float64, ...}``, for reports and errors."""
    if isinstance(obj, dict):
        if depth > 3:
            return "{...}"
        return "{" + ", ".join(f"{k}{describe_keys(v, depth + 1)}" for k, v in obj.items()) + "}"
    if isinstance(obj, np.ndarray):
        return f"{obj.shape}{obj.dtype}".replace(" ", "")
    if isinstance(obj, (list, tuple)):
        return f"[{len(obj)}]"
    return f":{type(obj).__name__}"
