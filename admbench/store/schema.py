"""The store schema, declared once: every array a sequence may hold (DESIGN §3).

For each array: dtype, the shape of one frame (from the preprocessing parameters), whether it is
an image (one-frame chunks grouped into shards) and, for sensor data, the validity array that says
which frames of that sensor are usable. The pipeline, the writer, the checker, the training dataset
and the model all read these tables instead of restating them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from admbench.config.preprocess import RadarGrid

#: IMU window per frame: 16 instants x [wx, wy, wz, ax, ay, az] spanning [t_{k-1}, t_k].
IMU_SAMPLES = 16
IMU_SHAPE = (IMU_SAMPLES, 6)
#: The radar parameters that fix the grid's shape.
_RADAR_EXTENT = ("x_min", "x_max", "y_min", "y_max", "resolution")


def _radar_shape(p: dict[str, Any]) -> tuple[int, ...]:
    """(3, rows, cols) of the grid the store's radar parameters describe (the grid's own formula)."""
    return (3, *RadarGrid(**{key: p[key] for key in _RADAR_EXTENT}).shape)


@dataclass(frozen=True)
class ArraySchema:
    """One per-frame array: name, dtype, frame shape from the stream parameters, image chunking."""

    name: str
    dtype: str
    shape: Callable[[dict[str, Any]], tuple[int, ...]]
    image: bool = False
    stream: str | None = None  #: the sensor stream it belongs to (None: frame bookkeeping)


#: Arrays every sequence holds, whatever its sensors.
BASE = (ArraySchema("time", "float64", lambda p: ()), ArraySchema("pose", "float64", lambda p: (4, 4)),
        ArraySchema("frame_valid", "bool", lambda p: ()))
#: Sensor data arrays, by stream (the model's sensor names).
SENSOR_DATA = {
    "lidar": ArraySchema("lidar", "float16", lambda p: (6, p["height"], p["width"]), True, "lidar"),
    "rgb": ArraySchema("rgb", "uint8", lambda p: (3, p["height"], p["width"]), True, "rgb"),
    "radar": ArraySchema("radar_bev", "float16", _radar_shape, True, "radar"),
    "imu": ArraySchema("imu", "float32", lambda p: IMU_SHAPE, False, "imu"),
}
#: Per-sensor validity: False where that sensor's frame (or, for the IMU, window) is unusable
#: while the frame's time and pose may still be good.
VALID_ARRAY = {stream: f"{stream}_valid" for stream in SENSOR_DATA}
#: Streams whose data is one array per frame (a window of T steps reads T+1 of them).
FRAME_STREAMS = ("lidar", "rgb", "radar")
#: model sensor name -> data array name
SENSOR_ARRAYS = {stream: spec.name for stream, spec in SENSOR_DATA.items()}
#: array name -> dtype, for every array a store may hold
DTYPES = {a.name: a.dtype for a in BASE} | {a.name: a.dtype for a in SENSOR_DATA.values()} | \
    {v: "bool" for v in VALID_ARRAY.values()}


def expected_shapes(params: dict[str, Any]) -> dict[str, tuple[int, ...]]:
    """Frame shape of each array that the recorded preprocessing `params` determine."""
    shapes = {a.name: a.shape({}) for a in BASE}
    shapes["imu"] = IMU_SHAPE
    for stream in FRAME_STREAMS:
        if stream in params:
            try:
                shapes[SENSOR_ARRAYS[stream]] = tuple(SENSOR_DATA[stream].shape(params[stream]))
            except (KeyError, TypeError, ZeroDivisionError):
                pass
    for v in VALID_ARRAY.values():
        shapes[v] = ()
    return shapes
