"""Registry of per-sensor transforms: raw RawFrame field -> stored arrays.

The pipeline looks up one `SensorTransform` per requested stream. Built-in ones are registered
by `lidar.py` (points -> lidar image) and `camera.py` (rgb -> resized rgb); another module
(e.g. `radar.py`) registers its own with `register_transform` and it is used for every dataset.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from admbench.errors import ConfigError

#: (stored arrays of one frame, additive counters such as points kept) from a transform.
TransformResult = tuple[dict[str, np.ndarray], dict[str, float]]


@dataclass(frozen=True)
class OutputSpec:
    """One stored array a transform produces.

    ``frame_shape(params)`` gives the shape of one frame from the stream's parameters.
    ``stats_mask(frame)`` selects the pixels/cells over which per-channel (axis 0) mean and std
    are accumulated; ``None`` means: no statistics for this array.
    """

    name: str
    frame_shape: Callable[[dict[str, Any]], tuple[int, ...]]
    dtype: str
    image: bool = True
    stats_mask: Callable[[np.ndarray], np.ndarray] | None = None


@dataclass(frozen=True)
class SensorTransform:
    """How the RawFrame field ``field`` of stream ``stream`` becomes stored arrays."""

    stream: str  #: sensor name as in `admbench.sensor_sets.SENSORS` ("lidar", "rgb", "radar")
    field: str  #: RawFrame attribute holding the raw data ("points", "rgb", "radar")
    apply: Callable[[np.ndarray, dict[str, Any]], TransformResult]
    outputs: tuple[OutputSpec, ...]
    defaults: dict[str, Any] = field(default_factory=dict)
    validate: Callable[[dict[str, Any]], None] | None = None  #: raises ConfigError on bad parameters


_TRANSFORMS: dict[str, SensorTransform] = {}
_BUILTIN = ("lidar", "camera", "radar")


def register_transform(transform: SensorTransform) -> SensorTransform:
    """Make `transform` the one used for its stream."""
    _TRANSFORMS[transform.stream] = transform
    return transform


def _load_builtins() -> None:
    for mod in _BUILTIN:
        if importlib.util.find_spec(f"admbench.preprocess.transforms.{mod}") is not None:
            importlib.import_module(f"admbench.preprocess.transforms.{mod}")


def get_transform(stream: str) -> SensorTransform | None:
    """The transform registered for `stream`, or None for streams stored as delivered (imu)."""
    _load_builtins()
    return _TRANSFORMS.get(stream)


def resolve_params(streams: list[str], params: dict[str, Any] | None) -> dict[str, Any]:
    """Fill every requested stream's parameters with the transform's defaults, then validate.

    A key the transform does not know is refused by name (a typo would otherwise be recorded and ignored)."""
    params = {k: (dict(v) if isinstance(v, dict) else v) for k, v in (params or {}).items()}
    for stream in streams:
        tr = get_transform(stream)
        if tr is None:
            continue
        given = params.get(stream) or {}
        unknown = sorted(str(k) for k in set(given) - set(tr.defaults))
        if unknown:
            raise ConfigError(f"{stream}: unknown key(s) {', '.join(f'{stream}.{k}' for k in unknown)} "
                              f"(known: {', '.join(sorted(tr.defaults))})")
        merged = {**tr.defaults, **given}
        if tr.validate is not None:
            tr.validate(merged)
        params[stream] = merged
    return params
