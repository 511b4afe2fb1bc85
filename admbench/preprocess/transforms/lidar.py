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

import functools
import math
from typing import Any

import cv2
import numpy as np

from admbench.config.fields import section_defaults
from admbench.config.preprocess import LidarParams
from admbench.preprocess.float16 import nonzero_float16, to_float16
from admbench.preprocess.transforms import OutputSpec, SensorTransform, register_transform
from admbench.preprocess.transforms.normals import vertex_normals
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
        u = image_columns(cx, cy, width)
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


def _exact_columns(cx: np.ndarray, cy: np.ndarray, width: int) -> np.ndarray:
    """floor(½(1 − atan2(y, x)/π)·W) in float32, operation by operation: the definition of a point's column."""
    u = np.arctan2(cy, cx)
    u /= np.pi
    np.subtract(1.0, u, out=u)
    u *= 0.5
    u *= width
    np.floor(u, out=u)
    return u


def image_columns(cx: np.ndarray, cy: np.ndarray, width: int) -> np.ndarray:
    """`_exact_columns`, fast: numpy's float32 atan2 is scalar (~15 ns a point, a third of the projection).

    OpenCV's vectorised ``cv2.phase`` gives the angle to about 1e-4 rad, so each point's column is found
    from it, and only points within a safety margin of a column boundary (about a tenth of them), within
    1 mm of the sensor's axis or not finite are computed again exactly. The margin comes from the accuracy
    ``cv2.phase`` shows in a probe over every direction; without a usable accuracy every point takes the
    exact path. Either way the columns are identical.
    """
    margin = _phase_margin_columns(width)
    if margin is None or cx.ndim != 1 or cx.size < 64:
        return _exact_columns(cx, cy, width)
    u = cv2.phase(cx, cy).reshape(-1).astype(np.float64)              # [0, 2π)
    np.subtract(u, 2.0 * math.pi, out=u, where=u > math.pi)             # atan2's (−π, π]
    u *= -0.5 * width / math.pi
    u += 0.5 * width                                                     # ½(1 − angle/π)·W
    col = np.floor(u)
    frac = np.subtract(u, col, out=u)
    sure = (frac > margin) & (frac < 1.0 - margin) & (cx * cx + cy * cy >= _AXIS_M ** 2)
    unsure = np.flatnonzero(~sure)
    out = col.astype(np.float32)
    out[unsure] = _exact_columns(cx[unsure], cy[unsure], width)
    return out


#: Points nearer than this to the sensor's vertical axis take the exact path (the probe starts there).
_AXIS_M = 1e-3


@functools.cache
def _phase_margin_columns(width: int) -> float | None:
    """Twice the largest angle error of ``cv2.phase`` over a dense ring of directions and distances from
    1 mm to 1 km, in columns, plus the float32 path's own rounding; None when OpenCV cannot be used here or
    its margin would exceed a quarter of a column."""
    theta = np.linspace(-math.pi, math.pi, 200_003)
    rng = np.random.default_rng(0)
    worst = 0.0
    for scale in (_AXIS_M, 1e-1, 1.0, 80.0, 1e3):
        radius = scale * rng.uniform(1.0, 2.0, theta.size)
        x, y = (np.cos(theta) * radius).astype(np.float32), (np.sin(theta) * radius).astype(np.float32)
        try:
            got = cv2.phase(x, y).reshape(-1).astype(np.float64)
        except cv2.error:
            return None
        got[got > math.pi] -= 2.0 * math.pi
        err = np.abs(got - np.arctan2(y.astype(np.float64), x.astype(np.float64)))
        worst = max(worst, float(np.minimum(err, 2.0 * math.pi - err).max()))   # ±π are one direction
    margin = 2.0 * worst * width / (2.0 * math.pi) + 1e-3 + width * 2.0 ** -18
    return margin if np.isfinite(margin) and margin < 0.25 else None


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
