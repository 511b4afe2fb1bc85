"""Surface normals from a spherical vertex image, O(H·W) (DESIGN §3).

Each pixel's normal is the sum of the cross products of its four neighbour quadrants
(right/down, down/left, left/up, up/right) whose neighbours exist and lie within a relative
depth jump of the pixel, normalised and flipped to face the sensor at the origin. Pixels
with no valid quadrant get a zero normal. Columns wrap around (the scan is 360°).

Speed (numpy passes over H·W float32 planes are the whole cost): the differences to the
previous column and to the previous row are computed once each, since left[u] = −right[u−1]
and up[v] = −down[v−1] exactly in IEEE arithmetic; the quadrants that use the negated
differences subtract instead of add, which gives bit-identical sums. Masks replace
``np.where`` and every per-quadrant temporary is a reused buffer.
"""

from __future__ import annotations

import numpy as np

from admbench.config.fields import default_of
from admbench.config.preprocess import LidarParams

#: Default largest allowed |r_neighbour - r| / r for a neighbour to count as the same surface.
DEFAULT_MAX_DEPTH_JUMP = default_of(LidarParams, "max_depth_jump")

_TINY = np.float32(1e-30)


def vertex_normals(vertex: np.ndarray, valid: np.ndarray, max_depth_jump: float = DEFAULT_MAX_DEPTH_JUMP,
                   ) -> np.ndarray:
    """(3, H, W) float32 unit normals facing the sensor (zero where undefined).

    `vertex`: (3, H, W) float32 points per pixel; `valid`: (H, W) bool filled pixels.
    """
    v = np.asarray(vertex, dtype=np.float32)
    valid = np.asarray(valid, dtype=bool)
    h, w = valid.shape
    x, y, z = v[0], v[1], v[2]
    r = np.sqrt(x * x + y * y + z * z)
    tol = max_depth_jump * r
    # (x, y, z, r) minus the previous column, [u] = p[u] − p[u−1] (columns wrap; entry w repeats entry 0), and
    # minus the previous row, [v] = p[v] − p[v−1] (rows beyond the image count as 0; no pixel there is valid).
    horizontal = np.empty((4, h, w + 1), dtype=np.float32)
    np.subtract(v[:, :, :1], v[:, :, -1:], out=horizontal[:3, :, :1])
    np.subtract(v[:, :, 1:], v[:, :, :-1], out=horizontal[:3, :, 1:w])
    np.subtract(r[:, 1:], r[:, :-1], out=horizontal[3, :, 1:w])
    np.subtract(r[:, :1], r[:, -1:], out=horizontal[3, :, :1])
    horizontal[:, :, w] = horizontal[:, :, 0]
    vertical = np.empty((4, h + 1, w), dtype=np.float32)
    vertical[:3, 0] = v[:, 0]
    np.subtract(v[:, 1:], v[:, :-1], out=vertical[:3, 1:h])
    np.negative(v[:, -1], out=vertical[:3, h])
    vertical[3, 0] = r[0]
    np.subtract(r[1:], r[:-1], out=vertical[3, 1:h])
    np.negative(r[-1], out=vertical[3, h])
    # Both ends of each edge filled; |range jump| is then compared with the centre pixel's tolerance.
    pair_h = np.empty((h, w + 1), dtype=bool)
    np.logical_and(valid, np.roll(valid, 1, axis=1), out=pair_h[:, :w])
    pair_h[:, w] = pair_h[:, 0]
    pair_v = np.zeros((h + 1, w), dtype=bool)
    np.logical_and(valid[1:], valid[:-1], out=pair_v[1:h])
    np.abs(horizontal[3], out=horizontal[3])
    np.abs(vertical[3], out=vertical[3])

    def same_surface(pair: np.ndarray, jump: np.ndarray) -> np.ndarray:
        ok = jump <= tol
        ok &= pair
        return ok

    ok_right = same_surface(pair_h[:, 1:], horizontal[3, :, 1:])
    ok_left = same_surface(pair_h[:, :-1], horizontal[3, :, :-1])
    ok_down, ok_up = same_surface(pair_v[1:], vertical[3, 1:]), same_surface(pair_v[:-1], vertical[3, :-1])
    right, minus_left = horizontal[:3, :, 1:], horizontal[:3, :, :-1]
    down, minus_up = vertical[:3, 1:], vertical[:3, :-1]

    acc = np.zeros((3, h, w), dtype=np.float32)
    cross = np.empty((3, h, w), dtype=np.float32)
    tmp, norm = np.empty((h, w), dtype=np.float32), np.empty((h, w), dtype=np.float32)
    both, nonzero = np.empty((h, w), dtype=bool), np.empty((h, w), dtype=bool)
    # Quadrants r/d, d/l, l/u, u/r as (a, b, validities, whether a x b is negated in the stored differences).
    for a, b, ok_a, ok_b, negated in ((right, down, ok_right, ok_down, False),
                                      (down, minus_left, ok_down, ok_left, True),
                                      (minus_left, minus_up, ok_left, ok_up, False),
                                      (minus_up, right, ok_up, ok_right, True)):
        _cross(a, b, cross, tmp)
        _length(cross, norm, tmp)
        # Unit quadrant normals, so long grazing neighbour differences do not dominate.
        np.logical_and(ok_a, ok_b, out=both)
        np.greater(norm, 0, out=nonzero)
        both &= nonzero
        np.maximum(norm, _TINY, out=norm)
        np.divide(both, norm, out=norm)
        cross *= norm
        if negated:
            acc -= cross
        else:
            acc += cross
    _length(acc, norm, tmp)
    has = norm > 1e-6
    # Unit length, and flipped to face the sensor at the origin: scale = ±1 / |n| where defined, else 0.
    np.multiply(acc, v, out=cross)
    np.add(cross[0], cross[1], out=tmp)
    tmp += cross[2]
    away = tmp > 0
    away &= has
    scale = has.astype(np.float32)
    scale -= np.float32(2.0) * away
    np.maximum(norm, _TINY, out=norm)
    np.divide(scale, norm, out=scale)
    acc *= scale
    return acc

def _cross(a: np.ndarray, b: np.ndarray, out: np.ndarray, tmp: np.ndarray) -> None:
    """out = a × b for (3, H, W) component stacks, component by component."""
    ax, ay, az = a
    bx, by, bz = b
    for o, p, q, s, t in ((out[0], ay, bz, az, by), (out[1], az, bx, ax, bz), (out[2], ax, by, ay, bx)):
        np.multiply(p, q, out=o)
        np.multiply(s, t, out=tmp)
        o -= tmp

def _length(vec: np.ndarray, out: np.ndarray, tmp: np.ndarray) -> None:
    """out = |vec| for a (3, H, W) component stack, as sqrt(x·x + y·y + z·z)."""
    np.multiply(vec[0], vec[0], out=out)
    np.multiply(vec[1], vec[1], out=tmp)
    out += tmp
    np.multiply(vec[2], vec[2], out=tmp)
    out += tmp
    np.sqrt(out, out=out)
