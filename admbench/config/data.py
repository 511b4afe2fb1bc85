"""The `data:` section: the frame training targets are expressed in, and seeded augmentation (`augment:`).

Augmentation / degradation injection is all off by default; a run's setting is saved with its config, so
its robustness setting is explicit and reproducible.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from admbench.config.checks import check_choices, refuse_unknown
from admbench.config.fields import setting
from admbench.degrade.grammar import normalise_degradations
from admbench.errors import ConfigError

#: `data.motion_frame`: body = one x-fwd/y-left/z-up convention for every dataset; native = as stored.
MOTION_FRAMES = ("body", "native")
PROBABILITIES = ("sensor_dropout", "lidar_attenuation_prob", "image_darken_prob", "degrade_prob", "mirror_prob")


@dataclass
class Augment:
    """Seeded augmentation and degradation injection (all off by default)."""

    imu_noise: float = setting(0.0, "Std of white noise added to normalised IMU samples.")
    sensor_dropout: float = setting(0.0, "Per sensor, independently: probability it is masked out for a whole "
                                    "window.")
    lidar_max_range: float | None = setting(None, "Metres; pixels beyond are emptied (fog-like attenuation).")
    lidar_attenuation_prob: float = setting(0.0, "Probability a window gets the range limit.")
    image_darken: float = setting(1.0, "Multiply RGB intensities (night-like), applied with image_darken_prob.")
    image_darken_prob: float = setting(0.0, "Probability a window is darkened.")
    degrade: tuple[str, ...] = setting((), "SENSOR=KIND[:LEVEL] specs (admbench.degrade.window); one drawn per "
                                       "window ...", may_be_empty=True)
    degrade_prob: float = setting(0.0, "... with this probability (the sensor is still fed: degraded, not masked).")
    mirror_prob: float = setting(0.0, "Probability a window is reflected left-right (admbench.windows.mirror).")

    def __post_init__(self) -> None:
        def number(key: str) -> float:
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or value != value:
                raise ConfigError(f"data.augment.{key}: {value!r} must be a number")
            return value

        for key in PROBABILITIES:
            if not 0 <= number(key) <= 1:
                raise ConfigError(f"data.augment.{key}: {getattr(self, key)!r} must be a probability in [0, 1]")
        for key in ("imu_noise", "image_darken"):
            if number(key) < 0:
                raise ConfigError(f"data.augment.{key}: {getattr(self, key)!r} must be >= 0")
        if self.lidar_max_range is not None and not number("lidar_max_range") > 0:
            raise ConfigError(f"data.augment.lidar_max_range: {self.lidar_max_range!r} must be > 0 metres or null")

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any] | None) -> Augment:
        """From `data.augment`; unknown options and bad degradation specs are refused by name."""
        if cfg is None:
            cfg = {}
        refuse_unknown(cls, "data.augment", cfg)
        cfg = dict(cfg)
        if "degrade" in cfg:
            cfg["degrade"] = normalise_degradations(cfg["degrade"])  # a bad spec fails here, named
        return cls(**cfg)

    @property
    def active(self) -> bool:
        return bool(self.imu_noise or self.sensor_dropout or self.lidar_attenuation_prob or self.image_darken_prob
                    or (self.degrade and self.degrade_prob) or self.mirror_prob)


@dataclass
class DataConfig:
    """How windows become training targets, and what augmentation they get."""

    motion_frame: str = setting("body", "body: targets in one x-fwd/y-left/z-up convention for every dataset; "
                                "native: as stored", choices=MOTION_FRAMES)
    augment: Augment = dataclasses.field(default_factory=Augment, metadata={"help": "Seeded augmentation."})

    def __post_init__(self) -> None:
        if isinstance(self.augment, Mapping):
            self.augment = Augment.from_config(self.augment)
        check_choices(self, "data")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | DataConfig | None) -> DataConfig:
        if isinstance(data, DataConfig):
            return data
        refuse_unknown(cls, "data", {} if data is None else data)
        return cls(**dict(data or {}))
