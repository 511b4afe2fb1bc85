"""One ray-casting call per sensor reading against the scene of that instant (static world plus moving cars).

The static mesh and the cars of an instant go into one RaycastingScene as two geometries, so every
query is a single call; surface properties live in contiguous per-triangle arrays and are gathered
by (geometry offset + primitive id) only when a sensor asks for them.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import open3d as o3d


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
    """A RaycastingScene and its surface table; geometry g's triangles start at row offsets[g] of the table."""

    scene: o3d.t.geometry.RaycastingScene
    offsets: np.ndarray
    table: SurfaceTable


def build_scene(meshes, velocities, tensors=None) -> CastScene:
    """Scene of SceneMesh-like parts (vertices, triangles, albedo, reflectivity, tag, texture), one geometry each.

    ``velocities`` gives (F, 3) per-triangle velocities or None (static) per mesh; ``tensors`` may hold
    ready open3d (vertices, triangles) tensors of the first mesh, reused across frames.
    """
    scene = o3d.t.geometry.RaycastingScene()
    for i, m in enumerate(meshes):
        v, f = tensors if (i == 0 and tensors is not None) else (o3d.core.Tensor(m.vertices), o3d.core.Tensor(m.triangles))
        scene.add_triangles(v, f)
    sizes = [len(m.triangles) for m in meshes]
    vel = [np.zeros((n, 3), np.float32) if u is None else np.asarray(u, np.float32) for n, u in zip(sizes, velocities)]
    cat = lambda name: np.concatenate([getattr(m, name) for m in meshes])  # noqa: E731
    table = SurfaceTable(cat("albedo"), cat("reflectivity"), cat("tag"), cat("texture"), np.concatenate(vel))
    return CastScene(scene, np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64), table)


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
    """Closest hits of unit rays (N, 3) from origins (N, 3) or (3,)."""
    r = scene.scene.cast_rays(_rays(origins, dirs))
    t = r["t_hit"].numpy()
    index = np.flatnonzero(np.isfinite(t))
    geometry = r["geometry_ids"].numpy()[index]
    triangle = r["primitive_ids"].numpy()[index].astype(np.int64)
    if len(scene.offsets) > 1:
        triangle += scene.offsets[geometry]
    return Hits(t.astype(np.float64), index, r["primitive_normals"].numpy()[index], triangle, scene.table)


def occluded(scene: CastScene, origins: np.ndarray, dirs: np.ndarray, max_distance: float = np.inf) -> np.ndarray:
    """Any-hit test (cheaper than a closest-hit cast): True where something lies within max_distance along the ray."""
    return scene.scene.test_occlusions(_rays(origins, dirs), tfar=max_distance).numpy().astype(bool)
