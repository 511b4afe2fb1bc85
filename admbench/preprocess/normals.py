"""Surface normals from a spherical vertex image, O(H·W) (DESIGN §3).

Each pixel's normal is the sum of the cross products of its four neighbour quadrants
(right/down, down/left, left/up, up/right) whose neighbours exist and lie within a relative
depth jump of the pixel, normalised and flipped to face the sensor at the origin. Pixels
with no valid quadrant get a zero normal. Columns wrap around (the scan is 360°).
"""

from __future__ import annotations

import numpy as np

#: Default largest allowed |r_neighbour - r| / r for a neighbour to count as the same surface.
DEFAULT_MAX_DEPTH_JUMP = 0.2


def vertex_normals(vertex: np.ndarray, valid: np.ndarray, max_depth_jump: float = DEFAULT_MAX_DEPTH_JUMP,
                   ) -> np.ndarray:
    """(3, H, W) float32 unit normals facing the sensor (zero where undefined).

    `vertex`: (3, H, W) float32 points per pixel; `valid`: (H, W) bool filled pixels.
    """
    v = np.asarray(vertex, dtype=np.float32)
    r = np.sqrt((v * v).sum(axis=0))
    # Neighbour differences and validity in four directions; rows do not wrap, columns do.
    def shift(a: np.ndarray, dv: int, du: int, fill) -> np.ndarray:
        out = np.roll(a, (-dv, -du), axis=(-2, -1))
        if dv > 0:
            out[..., -dv:, :] = fill
        elif dv < 0:
            out[..., :-dv, :] = fill
        return out

    dirs = {}
    for key, (dv, du) in {"right": (0, 1), "down": (1, 0), "left": (0, -1), "up": (-1, 0)}.items():
        nv = shift(v, dv, du, 0.0)
        nr = shift(r, dv, du, 0.0)
        ok = shift(valid, dv, du, False) & valid & (np.abs(nr - r) <= max_depth_jump * r)
        dirs[key] = (nv - v, ok)
    normal = np.zeros_like(v)
    for a, b in (("right", "down"), ("down", "left"), ("left", "up"), ("up", "right")):
        (da, oka), (db, okb) = dirs[a], dirs[b]
        c = np.cross(da, db, axis=0)
        # Normalise each quadrant so that long, grazing neighbour differences do not dominate.
        n = np.sqrt((c * c).sum(axis=0))
        ok = oka & okb & (n > 0)
        normal += np.where(ok, c / np.where(n > 0, n, 1.0), 0.0)
    norm = np.sqrt((normal * normal).sum(axis=0))
    has = norm > 1e-6
    normal = np.where(has, normal / np.where(has, norm, 1.0), 0.0)
    facing = (normal * v).sum(axis=0) > 0  # pointing away from the sensor at the origin
    normal = np.where(facing, -normal, normal)
    return normal.astype(np.float32)
