"""LiDAR points back out of a store's vertex image, placed in the world by the ground-truth pose.

The store keeps each scan as a spherical projection (DESIGN §3): channels 3-5 are the vertex image (x, y, z
in the LiDAR frame), an empty pixel is all zeros. A point's world position is
``T_world_body @ T_body_lidar @ p``; the LiDAR-to-body extrinsic is whichever the store recorded.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: Where each kind of store records the LiDAR-to-body transform (KITTI: body = cam0; CARLA-Loc, bags).
EXTRINSIC_KEYS = ("T_cam0_velo", "T_body_lidar")


def lidar_to_body(attrs: dict[str, Any]) -> tuple[np.ndarray, str | None]:
    """The 4x4 LiDAR-to-body transform a sequence records, and the key it came from (identity, None if none)."""
    places = [attrs, attrs.get("extrinsics") or {}, attrs.get("calibration") or {}]
    for key in EXTRINSIC_KEYS:
        for place in places:
            value = place.get(key) if isinstance(place, dict) else None
            if value is not None:
                matrix = np.asarray(value, dtype=np.float64)
                if matrix.shape == (4, 4) and np.all(np.isfinite(matrix)):
                    return matrix, key
    return np.eye(4), None


def vertex_points(lidar: np.ndarray) -> np.ndarray:
    """(M, 3) float32 points of the filled pixels of one (6, H, W) LiDAR image (empty pixels are zero)."""
    xyz = np.asarray(lidar[3:6], dtype=np.float32).reshape(3, -1).T
    keep = np.any(xyz != 0, axis=1) & np.all(np.isfinite(xyz), axis=1)
    return xyz[keep]


def subsample(points: np.ndarray, max_points: int | None, seed: int = 0) -> np.ndarray:
    """At most ``max_points`` of ``points`` (an even stride, so the scan keeps its shape; all when None)."""
    if max_points is None or len(points) <= max_points:
        return points
    index = np.linspace(0, len(points) - 1, max_points).round().astype(np.int64)
    return points[index]


def to_world(points: np.ndarray, T_world_body: np.ndarray, T_body_lidar: np.ndarray) -> np.ndarray:
    """(M, 3) LiDAR-frame points in the world frame."""
    T = np.asarray(T_world_body, dtype=np.float64) @ T_body_lidar
    return (points.astype(np.float64) @ T[:3, :3].T + T[:3, 3]).astype(np.float32)


def height_colours(points_lidar: np.ndarray, low: float = -2.5, high: float = 3.0) -> np.ndarray:
    """(M, 3) uint8 colours by height above the sensor (the LiDAR frame's z), so the ground stands out."""
    from matplotlib import colormaps

    if len(points_lidar) == 0:
        return np.zeros((0, 3), np.uint8)
    z = np.clip((points_lidar[:, 2] - low) / (high - low), 0.0, 1.0)
    return (colormaps["turbo"](z)[:, :3] * 255).astype(np.uint8)
