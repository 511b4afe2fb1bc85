"""The `train:` section (declared in `admbench.config.train`, re-exported here) and config comparison."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from admbench.config.train import LOGGERS, OPTIMIZERS, PRECISIONS, SCHEDULES, TrainConfig  # noqa: F401


def config_differences(given: Mapping[str, Any], used: Mapping[str, Any], prefix: str = "") -> list[str]:
    """Dotted keys whose values differ between two configs, as `key (given X, run uses Y)`."""
    out = []
    for key in sorted(set(given) | set(used)):
        a, b = given.get(key), used.get(key)
        name = f"{prefix}{key}"
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            out += config_differences(a, b, name + ".")
        elif a != b:
            out.append(f"{name} (given {a!r}, run uses {b!r})")
    return out
