"""LiDAR scan -> 6-channel spherical image [normals; vertices] (DESIGN §3, RangeNet++ projection).

yaw = atan2(y, x), pitch = asin(z / r); u = ½(1 − yaw/π)·W, v = (1 − (pitch − fov_down)/fov)·H.
The nearest point wins each pixel: packed (range in mm, point index) keys reduced with
``np.minimum.at``, which is exact and deterministic (ties go to the lower index).

Speed: every point goes through the same arithmetic without being compacted first (points
outside the field of view or the range limits are sent to one spare pixel that is thrown
away), pixel ids are formed in float32 (exact below 2^24 pixels) and the vertex image is one
gather from a coordinate array whose extra zero column serves the empty pixels. The float16
image is written by OpenCV's vectorised conversion (`admbench.preprocess.float16`; numpy's cast is
scalar, ~2 ns a value); both round to nearest even, bit for bit.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from admbench.config.fields import section_defaults
from admbench.config.preprocess import LidarParams
from admbench.preprocess.float16 import nonzero_float16, to_float16
from admbench.preprocess.transforms.normals import vertex_normals
from admbench.preprocess.transforms import OutputSpec, SensorTransform, register_transform
from admbench.store.schema import SENSOR_DATA

#: KITTI HDL-64E defaults; every one is a CLI option and recorded in the store.
DEFAULTS: dict[str, Any] = section_defaults(LidarParams)
#: The projection a caller leaves out: the section's defaults.
_DEFAULT = LidarParams()

_LOW32 = np.int64(0xFFFFFFFF)
#: High half of the key of an empty pixel: above any real range in mm (< 2^31 mm, i.e. 2147 km).
_EMPTY_HIGH = np.int64(0x7FFFFFFF)


def spherical_projection(points: np.ndarray, *, height: int = _DEFAULT.height, width: int = _DEFAULT.width,
                         fov_up_deg: float = _DEFAULT.fov_up_deg, fov_down_deg: float = _DEFAULT.fov_down_deg,
                         min_range: float = _DEFAULT.min_range, max_range: float = _DEFAULT.max_range,
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Project points (N, ≥3) into a (3, H, W) float32 vertex image.

    Returns (vertex, filled (H, W) bool, index (H, W) int64 of the winning point or -1). Points
    outside the vertical field of view or the range limits are dropped.
    """
    pts = np.asarray(points)
    n, pixels = len(pts), height * width
    if n >= 1 << 32:
        raise ValueError(f"at most 2^32 - 1 points per scan, got {n}")
    coords = np.empty((3, n + 1), dtype=np.float32)  # column n: the zero vertex of empty pixels
    for i in range(3):
        coords[i, :n] = pts[:, i]
    coords[:, n] = 0.0
    cx, cy, cz = coords[0, :n], coords[1, :n], coords[2, :n]
    r = np.sqrt(cx * cx + cy * cy + cz * cz)
    fov_up, fov_down = math.radians(fov_up_deg), math.radians(fov_down_deg)
    with np.errstate(invalid="ignore", divide="ignore"):  # non-finite points are dropped below
        u = np.arctan2(cy, cx)
        u /= np.pi
        np.subtract(1.0, u, out=u)
        u *= 0.5
        u *= width
        np.floor(u, out=u)
        v = np.divide(cz, r)
        np.clip(v, -1.0, 1.0, out=v)
        np.arcsin(v, out=v)
        v -= fov_down
        v /= fov_up - fov_down
        np.subtract(1.0, v, out=v)
        v *= height
        np.floor(v, out=v)
        drop = ~(np.isfinite(r) & (r >= min_range) & (r <= max_range) & (v >= 0) & (v < height))
        np.clip(u, 0, width - 1, out=u)  # yaw = -pi maps to u = W
        if pixels >= 1 << 24:  # float32 pixel ids are exact below 2^24
            u, v = u.astype(np.float64), v.astype(np.float64)
        pix = v * width
        pix += u
        pix[drop] = pixels  # the spare pixel
        pix = pix.astype(np.intp)
        key = np.multiply(r, 1000.0)
        np.round(key, out=key)
        key[drop] = 0.0
        key = key.astype(np.int64)
    key <<= 32
    key |= np.arange(n, dtype=np.int64)
    empty = (_EMPTY_HIGH << 32) | np.int64(n)  # above every real key; its low bits index the zero column
    best = np.full(pixels + 1, empty, dtype=np.int64)
    np.minimum.at(best, pix, key)
    best = best[:pixels]
    filled = best != empty
    index = best & _LOW32
    vertex = np.take(coords, index, axis=1)
    index[~filled] = -1
    return vertex.reshape(3, height, width), filled.reshape(height, width), index.reshape(height, width)


def lidar_image(points: np.ndarray, params: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """The stored `lidar` array (6, H, W) float16 and counters (points, filled pixels)."""
    if points.ndim != 2 or points.shape[1] < 3:
        raise ValueError(f"points must be (N, >=3), got {points.shape}")
    p = {k: params[k] for k in ("height", "width", "fov_up_deg", "fov_down_deg", "min_range", "max_range")}
    vertex, filled, _ = spherical_projection(points, **p)
    image = np.empty((6, *filled.shape), dtype=np.float16)
    to_float16(vertex_normals(vertex, filled, params["max_depth_jump"]), image[:3])
    to_float16(vertex, image[3:])
    n_filled = int(filled.sum())
    return {"lidar": image}, {"points": len(points), "filled": n_filled, "pixels": filled.size}


def _validate(params: dict[str, Any]) -> None:
    """The section's own check (one set of rules and messages for the CLI, the store and library callers)."""
    LidarParams(**{key: params[key] for key in DEFAULTS}).check()


def _filled(image: np.ndarray) -> np.ndarray:
    return nonzero_float16(image[3:]).any(axis=0) if image.dtype == np.float16 else np.any(image[3:] != 0, axis=0)


register_transform(SensorTransform(
    stream="lidar", field="points", apply=lidar_image, defaults=DEFAULTS, validate=_validate,
    outputs=(OutputSpec("lidar", SENSOR_DATA["lidar"].shape, SENSOR_DATA["lidar"].dtype, image=True,
                        stats_mask=_filled),)))
