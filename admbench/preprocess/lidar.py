"""LiDAR scan -> 6-channel spherical image [normals; vertices] (DESIGN §3, RangeNet++ projection).

yaw = atan2(y, x), pitch = asin(z / r); u = ½(1 − yaw/π)·W, v = (1 − (pitch − fov_down)/fov)·H.
The nearest point wins each pixel: packed (range in mm, point index) keys reduced with
``np.minimum.at``, which is exact and deterministic (ties go to the lower index).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from admbench.errors import ConfigError
from admbench.preprocess.normals import DEFAULT_MAX_DEPTH_JUMP, vertex_normals
from admbench.preprocess.transforms import OutputSpec, SensorTransform, register_transform

#: KITTI HDL-64E defaults; every one is a CLI option and recorded in the store.
DEFAULTS: dict[str, Any] = {"height": 64, "width": 1024, "fov_up_deg": 3.0, "fov_down_deg": -25.0,
                            "min_range": 0.5, "max_range": 120.0, "max_depth_jump": DEFAULT_MAX_DEPTH_JUMP}

_EMPTY = np.iinfo(np.uint64).max


def spherical_projection(points: np.ndarray, height: int = 64, width: int = 1024, fov_up_deg: float = 3.0,
                         fov_down_deg: float = -25.0, min_range: float = 0.5, max_range: float = 120.0,
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Project points (N, ≥3) into a (3, H, W) float32 vertex image.

    Returns (vertex, filled (H, W) bool, index (H, W) int64 of the winning point or -1). Points
    outside the vertical field of view or the range limits are dropped.
    """
    xyz = np.asarray(points[:, :3], dtype=np.float32)
    cx, cy, cz = (np.ascontiguousarray(xyz[:, i]) for i in range(3))
    r = np.sqrt(cx * cx + cy * cy + cz * cz)
    fov_up, fov_down = math.radians(fov_up_deg), math.radians(fov_down_deg)
    keep = np.isfinite(r) & (r >= min_range) & (r <= max_range)
    idx = np.flatnonzero(keep)
    rk = r[idx]
    yaw = np.arctan2(cy[idx], cx[idx])
    pitch = np.arcsin(np.clip(cz[idx] / rk, -1.0, 1.0))
    u = np.floor(0.5 * (1.0 - yaw / np.pi) * width).astype(np.int64)
    v = np.floor((1.0 - (pitch - fov_down) / (fov_up - fov_down)) * height).astype(np.int64)
    inside = (v >= 0) & (v < height)
    u = np.clip(u[inside], 0, width - 1)  # yaw = -pi maps to u = W
    v, idx, rk = v[inside], idx[inside], rk[inside]
    key = (np.round(rk * 1000.0).astype(np.uint64) << np.uint64(32)) | idx.astype(np.uint64)
    best = np.full(height * width, _EMPTY, dtype=np.uint64)
    np.minimum.at(best, v * width + u, key)
    filled = best != _EMPTY
    index = np.full(height * width, -1, dtype=np.int64)
    index[filled] = (best[filled] & np.uint64(0xFFFFFFFF)).astype(np.int64)
    vertex = np.zeros((3, height * width), dtype=np.float32)
    win = index[filled]
    for i, c in enumerate((cx, cy, cz)):
        vertex[i, filled] = c[win]
    return vertex.reshape(3, height, width), filled.reshape(height, width), index.reshape(height, width)


def lidar_image(points: np.ndarray, params: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """The stored `lidar` array (6, H, W) float16 and counters (points, filled pixels)."""
    if points.ndim != 2 or points.shape[1] < 3:
        raise ValueError(f"points must be (N, >=3), got {points.shape}")
    p = {k: params[k] for k in ("height", "width", "fov_up_deg", "fov_down_deg", "min_range", "max_range")}
    vertex, filled, _ = spherical_projection(points, **p)
    normals = vertex_normals(vertex, filled, params["max_depth_jump"])
    image = np.concatenate([normals, vertex]).astype(np.float16)
    n_filled = int(filled.sum())
    return {"lidar": image}, {"points": len(points), "filled": n_filled, "pixels": filled.size}


def _validate(params: dict[str, Any]) -> None:
    if params["height"] < 2 or params["width"] < 2:
        raise ConfigError(f"lidar image size must be at least 2x2, got {params['height']}x{params['width']}")
    if params["fov_up_deg"] <= params["fov_down_deg"]:
        raise ConfigError(f"lidar fov_up ({params['fov_up_deg']}°) must exceed fov_down ({params['fov_down_deg']}°)")
    if not 0 <= params["min_range"] < params["max_range"]:
        raise ConfigError(f"lidar ranges need 0 <= min_range < max_range, got {params['min_range']}, "
                          f"{params['max_range']}")


def _filled(image: np.ndarray) -> np.ndarray:
    return np.any(image[3:] != 0, axis=0)


register_transform(SensorTransform(
    stream="lidar", field="points", apply=lidar_image, defaults=DEFAULTS, validate=_validate,
    outputs=(OutputSpec("lidar", lambda p: (6, p["height"], p["width"]), "float16", image=True,
                        stats_mask=_filled),)))
