"""The shared transforms on their own: spherical projection, vertex-image normals, camera resize."""

from __future__ import annotations

import math

import numpy as np
import pytest

from admbench.preprocess.transforms.camera import resize_rgb
from admbench.preprocess.transforms.lidar import DEFAULTS, lidar_image, spherical_projection
from admbench.preprocess.transforms.normals import vertex_normals

H, W, UP, DOWN = 64, 1024, 3.0, -25.0
FOV = math.radians(UP - DOWN)


def _pixel_angles(v, u, height=H, width=W):
    """(yaw, pitch) of the centre of pixel (v, u): the inverse of the projection formula."""
    yaw = math.pi * (1.0 - 2.0 * (u + 0.5) / width)
    pitch = math.radians(DOWN) + (1.0 - (v + 0.5) / height) * FOV
    return yaw, pitch


def _point(yaw, pitch, r):
    return [r * math.cos(pitch) * math.cos(yaw), r * math.cos(pitch) * math.sin(yaw), r * math.sin(pitch)]


def _project(points, **kw):
    params = {"height": H, "width": W, "fov_up_deg": UP, "fov_down_deg": DOWN, "min_range": 0.5,
              "max_range": 120.0, **kw}
    return spherical_projection(np.asarray(points, dtype=np.float32), **params)


# --- spherical projection -------------------------------------------------------------------------------------

def test_known_yaw_pitch_lands_in_expected_pixel():
    pixels = [(0, 0), (10, 256), (31, 512), (63, 1023), (40, 700), (5, 100)]
    pts = [_point(*_pixel_angles(v, u), r=8.0 + i) for i, (v, u) in enumerate(pixels)]
    vertex, filled, index = _project(pts)
    assert filled.sum() == len(pixels)
    for i, (v, u) in enumerate(pixels):
        assert filled[v, u] and index[v, u] == i
        assert np.allclose(vertex[:, v, u], pts[i], atol=1e-5)
    # Readable directions: straight ahead is the middle column, +y (left) a quarter in, the top row is fov_up.
    _, f, _ = _project([[10.0, 0.0, 0.0], [0.0, 10.0, 0.0]])
    v_horizon = int((1.0 - (0.0 - math.radians(DOWN)) / FOV) * H)
    assert f[v_horizon, W // 2] and f[v_horizon, W // 4]


def test_yaw_of_minus_pi_stays_in_the_image():
    vertex, filled, index = _project([[-10.0, -0.0, 0.0], [-10.0, 0.0, 0.0]])
    # Straight behind, just right (yaw = -pi) and just left (+pi) of the seam: the two edge columns.
    assert filled.sum() == 2
    assert np.flatnonzero(filled.any(axis=0)).tolist() == [0, W - 1]
    assert index[filled.any(axis=1)][:, [0, W - 1]].tolist() == [[1, 0]]


@pytest.mark.parametrize("near_first", [True, False])
def test_nearest_point_wins_a_shared_pixel(near_first):
    yaw, pitch = _pixel_angles(20, 300)
    near, far = _point(yaw, pitch, 5.0), _point(yaw + 1e-5, pitch - 1e-5, 12.0)  # same pixel, far behind
    pts = [near, far] if near_first else [far, near]
    vertex, filled, index = _project(pts)
    assert filled.sum() == 1
    assert index[20, 300] == (0 if near_first else 1)
    assert np.allclose(vertex[:, 20, 300], near, atol=1e-5)


def test_nearest_wins_among_many_points_per_pixel():
    rng = np.random.default_rng(0)
    yaw, pitch = _pixel_angles(33, 77)
    ranges = rng.uniform(2.0, 100.0, 50)
    pts = [_point(yaw, pitch, r) for r in ranges]
    _, _, index = _project(pts)
    assert index[33, 77] == int(np.argmin(ranges))


def test_points_outside_fov_or_range_are_dropped():
    yaw = 0.3
    inside = _point(yaw, math.radians(-10.0), 20.0)
    dropped = [_point(yaw, math.radians(UP + 1.0), 20.0),      # above the field of view
               _point(yaw, math.radians(DOWN - 1.0), 20.0),    # below it
               _point(yaw, math.radians(-10.0), 0.3),          # closer than min_range
               _point(yaw, math.radians(-10.0), 150.0),        # beyond max_range
               [np.nan, 1.0, 0.0], [np.inf, 0.0, 0.0]]         # not finite
    vertex, filled, index = _project([*dropped, inside])
    assert filled.sum() == 1 and index[filled].tolist() == [len(dropped)]
    assert not vertex[:, ~filled].any()
    # The range limits are options.
    _, f, _ = _project([_point(yaw, math.radians(-10.0), 150.0)], max_range=200.0)
    assert f.sum() == 1


def test_lidar_image_stacks_normals_then_vertices_in_float16():
    wall = _wall_vertex(10.0)
    pts = wall[0].reshape(3, -1).T[wall[1].ravel()]
    out, counters = lidar_image(pts, DEFAULTS)
    img = out["lidar"]
    assert img.shape == (6, H, W) and img.dtype == np.float16
    vertex, filled, _ = _project(pts)
    assert np.array_equal(img[3:], vertex.astype(np.float16))
    assert np.array_equal(img[:3], vertex_normals(vertex, filled, DEFAULTS["max_depth_jump"]).astype(np.float16))
    assert counters["points"] == len(pts) and counters["filled"] == filled.sum() == len(pts)


# --- normals --------------------------------------------------------------------------------------------------

def _rays(height=H, width=W):
    v, u = np.meshgrid(np.arange(height), np.arange(width), indexing="ij")
    yaw = np.pi * (1.0 - 2.0 * (u + 0.5) / width)
    pitch = np.radians(DOWN) + (1.0 - (v + 0.5) / height) * FOV
    return np.stack([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), np.sin(pitch)])


def _ground_vertex(height_m=1.73, min_depression_deg=4.0):
    """Vertex image of the plane z = -height_m for rays at least `min_depression_deg` below the horizon."""
    d = _rays()
    valid = d[2] < -math.sin(math.radians(min_depression_deg))
    t = np.where(valid, height_m / np.maximum(-d[2], 1e-9), 0.0)
    return (d * t).astype(np.float32), valid


def _wall_vertex(x_m, half_width_deg=50.0):
    """Vertex image of the wall x = x_m (ahead if > 0, behind if < 0) within ±half_width of its direction."""
    d = _rays()
    facing = np.sign(x_m) * d[0] > math.cos(math.radians(half_width_deg))
    t = np.where(facing, x_m / np.where(facing, d[0], 1.0), 0.0)
    return (d * t).astype(np.float32), facing


def _interior(valid):
    """Pixels whose four neighbours are valid too (rows do not wrap, columns do)."""
    inner = valid.copy()
    inner[1:] &= valid[:-1]
    inner[:-1] &= valid[1:]
    inner[0] = inner[-1] = False
    return inner & np.roll(valid, 1, axis=1) & np.roll(valid, -1, axis=1)


def _angle_to(normals, target):
    dot = np.tensordot(np.asarray(target, dtype=np.float64), normals.astype(np.float64), axes=1)
    return np.degrees(np.arccos(np.clip(dot, -1.0, 1.0)))


def test_ground_plane_normal_is_up():
    vertex, valid = _ground_vertex()
    n = vertex_normals(vertex, valid)
    inner = _interior(valid)
    assert inner.sum() > 20000
    assert _angle_to(n[:, inner], [0, 0, 1]).max() < 0.05  # facing the sensor 1.73 m above the road
    assert np.allclose(np.linalg.norm(n[:, valid], axis=0), 1.0, atol=1e-5)


@pytest.mark.parametrize("x_m, expected", [(10.0, [-1, 0, 0]), (-6.0, [1, 0, 0])])
def test_wall_normal_faces_the_sensor(x_m, expected):
    vertex, valid = _wall_vertex(x_m)
    n = vertex_normals(vertex, valid)
    inner = _interior(valid)
    assert inner.sum() > 5000
    assert _angle_to(n[:, inner], expected).max() < 0.05
    # Facing the sensor everywhere a normal exists, edges included.
    has = np.linalg.norm(n, axis=0) > 0
    assert np.all((n * vertex).sum(axis=0)[has] < 0)


def test_wall_behind_uses_wrapping_columns():
    """Only columns W-1 and 0 filled: column 0's horizontal neighbour exists only across the wrap."""
    vertex, valid = _wall_vertex(-6.0)
    keep = np.zeros_like(valid)
    keep[:, [0, W - 1]] = True
    valid = valid & keep
    vertex = vertex * valid
    n = vertex_normals(vertex, valid)
    rows = np.flatnonzero(valid[:, 0])[1:-1]
    assert rows.size > 30
    assert _angle_to(n[:, rows, 0], [1, 0, 0]).max() < 0.05
    assert _angle_to(n[:, rows, W - 1], [1, 0, 0]).max() < 0.05


def test_zero_normal_at_depth_jump_and_edges_not_smoothed():
    vertex, valid = _wall_vertex(10.0)
    v0, u0 = 30, W // 2
    vertex[:, v0, u0] *= 0.5  # a point 5 m in front of the wall: every neighbour is a depth jump
    n = vertex_normals(vertex, valid)
    assert not n[:, v0, u0].any()
    # Its neighbours keep the wall's normal from their other quadrants.
    for dv, du in ((0, 1), (1, 0), (0, -1), (-1, 0)):
        assert _angle_to(n[:, v0 + dv, u0 + du], [-1, 0, 0]) < 0.05
    # The threshold decides: one large enough to bridge the 5 m step gives the pixel a normal again.
    assert np.linalg.norm(vertex_normals(vertex, valid, max_depth_jump=10.0)[:, v0, u0]) == pytest.approx(1.0)


def test_zero_normal_without_neighbours():
    vertex, valid = _wall_vertex(10.0)
    # An isolated pixel, and a one-row strip (horizontal neighbours only, no quadrant is complete).
    only = np.zeros_like(valid)
    only[20, W // 2] = True
    only[40, W // 2 - 50:W // 2 + 50] = True
    v = vertex * only
    n = vertex_normals(v, only)
    assert not n.any()
    # Empty pixels never get a normal, even next to filled ones.
    vertex_g, valid_g = _ground_vertex()
    n_g = vertex_normals(vertex_g, valid_g)
    assert not n_g[:, ~valid_g].any()
    # A 2x2 block: each pixel has exactly one complete quadrant, enough for the wall normal.
    block = np.zeros_like(valid)
    block[20:22, W // 2:W // 2 + 2] = True
    assert (valid & block).sum() == 4
    n_b = vertex_normals(vertex * block, block)
    assert _angle_to(n_b[:, 20:22, W // 2:W // 2 + 2].reshape(3, -1), [-1, 0, 0]).max() < 0.1


# --- camera ---------------------------------------------------------------------------------------------------

def test_resize_shape_dtype_and_rgb_order():
    img = np.zeros((376, 1241, 3), dtype=np.uint8)
    img[:, :600] = (255, 0, 0)      # red left
    img[:, 650:] = (0, 0, 255)      # blue right
    img[:100, 600:650] = (0, 200, 0)
    out = resize_rgb(img, 192, 640)
    assert out.shape == (3, 192, 640) and out.dtype == np.uint8 and out.flags.c_contiguous
    assert out[0, :, :300].min() == 255 and out[2, :, :300].max() == 0      # channel 0 is red
    assert out[2, :, 340:].min() == 255 and out[0, :, 340:].max() == 0      # channel 2 is blue
    assert out[1].max() > 150                                                # green stays in channel 1


def test_resize_constant_image_and_upscale():
    img = np.full((40, 60, 3), (10, 120, 250), dtype=np.uint8)
    down = resize_rgb(img, 20, 30)
    assert np.array_equal(down, np.broadcast_to(np.array([10, 120, 250], np.uint8)[:, None, None], (3, 20, 30)))
    up = resize_rgb(img, 80, 90)
    assert up.shape == (3, 80, 90) and np.array_equal(np.unique(up.reshape(3, -1), axis=1).ravel(), [10, 120, 250])


@pytest.mark.parametrize("bad", [np.zeros((10, 10), np.uint8), np.zeros((10, 10, 4), np.uint8),
                                 np.zeros((10, 10, 3), np.float32)])
def test_resize_rejects_non_rgb8(bad):
    with pytest.raises(ValueError, match="uint8"):
        resize_rgb(bad, 5, 5)


@pytest.mark.parametrize("width", [256, 1024, 2048])
def test_fast_columns_equal_the_exact_float32_definition(width):
    """Points on and beside every column boundary, on the axes, near the sensor, far, signed zeros, NaN, inf."""
    from admbench.preprocess.transforms.lidar import _exact_columns, image_columns

    rng = np.random.default_rng(width)
    k = np.repeat(np.arange(width + 1), 40)
    theta = np.pi * (1 - 2 * k / width) + rng.normal(0.0, 1e-6, k.size) * (rng.random(k.size) < 0.5)
    radius = rng.choice([2e-3, 0.5, 20.0, 120.0], k.size)
    x = np.concatenate([np.cos(theta) * radius, rng.normal(0, 30, 20_000), [0, -0.0, 1, -1, -5, np.nan, np.inf, 0, -3]])
    y = np.concatenate([np.sin(theta) * radius, rng.normal(0, 30, 20_000), [0, 0, -0.0, -0.0, 0, 1, 1, np.nan, -0.0]])
    x, y = x.astype(np.float32), y.astype(np.float32)
    with np.errstate(invalid="ignore"):
        fast, exact = image_columns(x, y, width), _exact_columns(x, y, width)
    assert fast.dtype == exact.dtype == np.float32
    assert np.array_equal(fast, exact, equal_nan=True)
