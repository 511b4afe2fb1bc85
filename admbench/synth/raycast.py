"""One ray-casting call per sensor reading and geometry against the scene of that instant.

The static world is one RaycastingScene built once per sequence: its bounding-volume hierarchy is
built on the first query and kept. The cars of an instant form a second, small scene rebuilt per
frame. A query casts against both and keeps the nearer hit (the static hit on a tie), which gives
the same closest hit as one scene holding both geometries, without rebuilding the world's hierarchy
every frame (that build was 40 % of a frame's time). Among hits at exactly the same distance (two
coincident cars) the lowest triangle wins, not whichever the caster's hierarchy happens to visit
first. Surface properties live in contiguous
per-triangle arrays and are gathered by (geometry offset + primitive id) only when a sensor asks.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import open3d as o3d

THREADS = int(os.environ.get("ADMBENCH_RAYCAST_THREADS", "0"))
"""Threads per ray-casting call (0: all cores). Frame workers use 1: N workers then use N cores, not N x all."""


@dataclass(frozen=True)
class SurfaceTable:
    """Per-triangle surface properties of every geometry of a scene, concatenated in geometry order."""

    albedo: np.ndarray        # (F, 3) float32
    reflectivity: np.ndarray  # (F,) float32
    tag: np.ndarray           # (F,) uint32 CARLA semantic tag
    texture: np.ndarray       # (F,) uint8 texture kind
    velocity: np.ndarray      # (F, 3) float32 world velocity (0 for static structure)


@dataclass(frozen=True)
class CastScene:
    """One RaycastingScene per geometry and their surface table; geometry g's triangles start at row offsets[g]."""

    scenes: tuple
    offsets: np.ndarray
    table: SurfaceTable
    meshes: tuple = ()     #: the geometries' meshes (vertices, triangles), for exact-tie normals


def geometry_scene(vertices, triangles) -> o3d.t.geometry.RaycastingScene:
    """A RaycastingScene of one triangle mesh (open3d tensors or arrays); keep it to reuse its hierarchy."""
    scene = o3d.t.geometry.RaycastingScene()
    as_tensor = lambda a: a if isinstance(a, o3d.core.Tensor) else o3d.core.Tensor(a)  # noqa: E731
    scene.add_triangles(as_tensor(vertices), as_tensor(triangles))
    return scene


def build_scene(meshes, velocities, scenes=None) -> CastScene:
    """Scene of SceneMesh-like parts (vertices, triangles, albedo, reflectivity, tag, texture), one geometry each.

    ``velocities`` gives (F, 3) per-triangle velocities or None (static) per mesh; ``scenes`` may hold
    ready RaycastingScenes of the first meshes (e.g. the static world's), reused across frames.
    """
    ready = list(scenes or ())
    built = tuple(ready[i] if i < len(ready) else geometry_scene(m.vertices, m.triangles) for i, m in enumerate(meshes))
    sizes = [len(m.triangles) for m in meshes]
    vel = [np.zeros((n, 3), np.float32) if u is None else np.asarray(u, np.float32) for n, u in zip(sizes, velocities)]
    cat = lambda name: np.concatenate([getattr(m, name) for m in meshes])  # noqa: E731
    table = SurfaceTable(cat("albedo"), cat("reflectivity"), cat("tag"), cat("texture"), np.concatenate(vel))
    return CastScene(built, np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64), table, tuple(meshes))


@dataclass
class Hits:
    """Per-ray results. ``index`` lists the rays that hit; the property arrays are given for those rays only."""

    t: np.ndarray             # (N,) distance along the unit ray, inf where nothing was hit
    index: np.ndarray         # (M,) indices of the rays that hit
    normal: np.ndarray        # (M, 3) unit surface normal (world), as the caster reports it
    triangle: np.ndarray      # (M,) row of the hit triangle in ``table``
    table: SurfaceTable

    @property
    def hit(self) -> np.ndarray:
        return np.isfinite(self.t)

    @cached_property
    def albedo(self) -> np.ndarray:         # (M, 3)
        return self.table.albedo[self.triangle]

    @cached_property
    def reflectivity(self) -> np.ndarray:   # (M,)
        return self.table.reflectivity[self.triangle]

    @cached_property
    def tag(self) -> np.ndarray:            # (M,) uint32
        return self.table.tag[self.triangle]

    @cached_property
    def texture(self) -> np.ndarray:        # (M,) uint8
        return self.table.texture[self.triangle]

    @cached_property
    def velocity(self) -> np.ndarray:       # (M, 3) world velocity of the hit surface
        return self.table.velocity[self.triangle]


def _rays(origins: np.ndarray, dirs: np.ndarray) -> o3d.core.Tensor:
    rays = np.empty((len(dirs), 6), dtype=np.float32)
    rays[:, :3] = origins
    rays[:, 3:] = dirs
    return o3d.core.Tensor(rays)


def cast(scene: CastScene, origins: np.ndarray, dirs: np.ndarray) -> Hits:
    """Closest hits of unit rays (N, 3) from origins (N, 3) or (3,), over every geometry of the scene."""
    rays = _rays(origins, dirs)
    r = scene.scenes[0].cast_rays(rays, nthreads=THREADS)
    t = r["t_hit"].numpy()
    primitive, normal = r["primitive_ids"].numpy(), r["primitive_normals"].numpy()
    geometry = np.zeros(len(t), np.int64)
    for g, other in enumerate(scene.scenes[1:], start=1):
        r = other.cast_rays(rays, nthreads=THREADS)
        t_g = r["t_hit"].numpy()
        nearer = t_g < t
        if nearer.any():
            rows = np.flatnonzero(nearer)
            prim_g, normal_g = _lowest_of_ties(other, scene.meshes[g], rays.numpy()[rows], t_g[rows],
                                               r["primitive_ids"].numpy()[rows], r["primitive_normals"].numpy()[rows])
            t[rows], primitive[rows], normal[rows], geometry[rows] = t_g[rows], prim_g, normal_g, g
    index = np.flatnonzero(np.isfinite(t))
    triangle = primitive[index].astype(np.int64) + scene.offsets[geometry[index]]
    return Hits(t.astype(np.float64), index, normal[index], triangle, scene.table)


def _lowest_of_ties(scene, mesh, rays: np.ndarray, t: np.ndarray, primitive: np.ndarray, normal: np.ndarray):
    """Primitive ids and normals of closest hits, the lowest id among hits at exactly the closest distance."""
    lx = scene.list_intersections(o3d.core.Tensor(np.ascontiguousarray(rays)), nthreads=THREADS)
    counts = np.diff(lx["ray_splits"].numpy())
    ray = np.repeat(np.arange(len(rays)), counts)
    t_all, prim_all = lx["t_hit"].numpy(), lx["primitive_ids"].numpy()
    tie = t_all == t[ray]
    lowest = np.full(len(rays), np.iinfo(np.int64).max)
    np.minimum.at(lowest, ray[tie], prim_all[tie].astype(np.int64))
    change = np.flatnonzero((lowest < primitive) & (np.bincount(ray[tie], minlength=len(rays)) > 1))
    if len(change) == 0:
        return primitive, normal
    primitive, normal = primitive.copy(), normal.copy()
    primitive[change] = lowest[change]
    v = np.asarray(mesh.vertices, np.float32)[np.asarray(mesh.triangles)[lowest[change]]]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    normal[change] = n / np.linalg.norm(n, axis=1, keepdims=True)
    return primitive, normal


def occluded(scene: CastScene, origins: np.ndarray, dirs: np.ndarray, max_distance: float = np.inf) -> np.ndarray:
    """Any-hit test (cheaper than a closest-hit cast): True where something lies within max_distance along the ray."""
    rays = _rays(origins, dirs)
    blocked = scene.scenes[0].test_occlusions(rays, tfar=max_distance, nthreads=THREADS).numpy().astype(bool)
    for other in scene.scenes[1:]:
        blocked |= other.test_occlusions(rays, tfar=max_distance, nthreads=THREADS).numpy().astype(bool)
    return blocked
