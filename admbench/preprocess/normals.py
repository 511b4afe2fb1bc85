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
    x, y, z = v[0], v[1], v[2]
    r = np.sqrt(x * x + y * y + z * z)
    tol = max_depth_jump * r
    # Neighbour differences (dx, dy, dz) and validity in four directions; rows do not wrap, columns do.
    dirs = []
    for dv, du in ((0, 1), (1, 0), (0, -1), (-1, 0)):
        ok = _shift(valid, dv, du, False) & valid
        nr = _shift(r, dv, du, 0.0)
        ok &= np.abs(nr - r) <= tol
        dirs.append((_shift(x, dv, du, 0.0) - x, _shift(y, dv, du, 0.0) - y, _shift(z, dv, du, 0.0) - z, ok))
    nx = np.zeros_like(x)
    ny = np.zeros_like(x)
    nz = np.zeros_like(x)
    for i in range(4):  # quadrants right/down, down/left, left/up, up/right
        ax, ay, az, oka = dirs[i]
        bx, by, bz, okb = dirs[(i + 1) % 4]
        cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
        n = np.sqrt(cx * cx + cy * cy + cz * cz)
        # Unit quadrant normals, so long grazing neighbour differences do not dominate.
        w = np.where(oka & okb & (n > 0), 1.0 / np.maximum(n, 1e-30), 0.0).astype(np.float32)
        nx += cx * w
        ny += cy * w
        nz += cz * w
    norm = np.sqrt(nx * nx + ny * ny + nz * nz)
    has = norm > 1e-6
    # Unit length, and flipped to face the sensor at the origin.
    sign = np.where((nx * x + ny * y + nz * z) > 0, -1.0, 1.0).astype(np.float32)
    scale = np.where(has, sign / np.maximum(norm, 1e-30), 0.0).astype(np.float32)
    return np.stack([nx * scale, ny * scale, nz * scale]).astype(np.float32)


def _shift(a: np.ndarray, dv: int, du: int, fill) -> np.ndarray:
    """a[v + dv, u + du] with columns wrapping and rows beyond the image set to `fill`."""
    out = np.roll(a, (-dv, -du), axis=(0, 1)) if dv else np.roll(a, -du, axis=1)
    if dv > 0:
        out[-dv:, :] = fill
    elif dv < 0:
        out[:-dv, :] = fill
    return out
