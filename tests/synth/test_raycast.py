"""The split ray caster (kept static hierarchy + per-frame car scene) against one scene holding everything."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import open3d as o3d

from admbench.synth.raycast import build_scene, cast, occluded


def _box(centre, size=1.0, tag=0):
    """A cube of 12 triangles as a SceneMesh-like part."""
    c = np.asarray(centre, np.float32)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], np.float32) * size / 2 + c
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
             (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    return corners, np.array(faces, np.uint32)


def _mesh(boxes, tag):
    verts, tris = [], []
    for c in boxes:
        v, f = _box(c)
        tris.append(f + sum(len(x) for x in verts))
        verts.append(v)
    v, f = np.concatenate(verts), np.concatenate(tris)
    n = len(f)
    return SimpleNamespace(vertices=v, triangles=f, albedo=np.full((n, 3), 0.5, np.float32),
                           reflectivity=np.full(n, 0.3, np.float32), tag=np.full(n, tag, np.uint32),
                           texture=np.zeros(n, np.uint8))


def _rays(n=4000, seed=0):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3)).astype(np.float32)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def test_the_closest_hit_over_two_scenes_is_the_one_scene_holding_both():
    rng = np.random.default_rng(1)
    static = _mesh(rng.uniform(-8, 8, (40, 3)), tag=1)
    cars = _mesh(rng.uniform(-6, 6, (10, 3)), tag=10)
    split = build_scene([static, cars], [None, np.ones((len(cars.triangles), 3))])
    one = o3d.t.geometry.RaycastingScene()
    for m in (static, cars):
        one.add_triangles(o3d.core.Tensor(m.vertices), o3d.core.Tensor(m.triangles))
    origin, dirs = np.zeros(3, np.float32), _rays()
    rays = np.concatenate([np.broadcast_to(origin, dirs.shape), dirs], axis=1)
    ref = one.cast_rays(o3d.core.Tensor(rays))
    hits = cast(split, origin, dirs)
    np.testing.assert_array_equal(hits.t.astype(np.float32), ref["t_hit"].numpy())
    expected_rows = np.where(ref["geometry_ids"].numpy()[hits.index] == 1, len(static.triangles), 0) \
        + ref["primitive_ids"].numpy()[hits.index]
    np.testing.assert_array_equal(hits.triangle, expected_rows)
    assert 0 < (hits.tag == 10).sum() < len(hits.index)   # both geometries seen
    np.testing.assert_array_equal(occluded(split, np.broadcast_to(origin, dirs.shape), dirs, 5.0),
                                  one.test_occlusions(o3d.core.Tensor(rays), tfar=5.0).numpy().astype(bool))


def test_coincident_cars_give_the_lower_triangle_whatever_the_hierarchy_visits_first():
    # Two cars at the same place: every ray that hits one hits the other at exactly the same distance.
    static = _mesh([(0.0, 0.0, -30.0)], tag=1)
    cars = _mesh([(3.0, 0.0, 0.0), (3.0, 0.0, 0.0)], tag=10)
    hits = cast(build_scene([static, cars], [None, None]), np.zeros(3, np.float32), _rays(20000))
    on_cars = hits.tag == 10
    assert on_cars.sum() > 50
    rows = hits.triangle[on_cars] - len(static.triangles)
    assert rows.max() < 12, "a hit on the second, coincident car: the lower triangle must win the tie"
