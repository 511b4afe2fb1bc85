"""Triangle-mesh building blocks of the synthetic worlds: template shapes, their instances, a mesh accumulator.

Every object is a scaled, yawed copy of a small template (box, prism, sphere); a scene is one
triangle soup with one albedo, LiDAR reflectivity, CARLA semantic tag and texture kind per triangle.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import open3d as o3d


def _template_box() -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return v, f


def _template_prism(sides: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Unit-radius, unit-height vertical prism with its base at z = 0."""
    a = np.arange(sides) * 2 * np.pi / sides
    ring = np.stack([np.cos(a), np.sin(a)], axis=1)
    v = np.vstack([np.c_[ring, np.zeros(sides)], np.c_[ring, np.ones(sides)], [[0, 0, 0], [0, 0, 1]]])
    f = []
    for i in range(sides):
        j = (i + 1) % sides
        f += [[i, j, sides + j], [i, sides + j, sides + i], [2 * sides, j, i], [2 * sides + 1, sides + i, sides + j]]
    return v, np.array(f)


def _template_sphere() -> tuple[np.ndarray, np.ndarray]:
    m = o3d.geometry.TriangleMesh.create_icosahedron(radius=1.0).subdivide_midpoint(1)
    v = np.asarray(m.vertices)
    return v / np.linalg.norm(v, axis=1, keepdims=True), np.asarray(m.triangles)


BOX, PRISM, SPHERE = _template_box(), _template_prism(), _template_sphere()


def instances(template, scale: np.ndarray, yaw: np.ndarray, centre: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Place N scaled, yawed copies of a template mesh: (N*V, 3) vertices and (N*F, 3) triangles."""
    v, f = template
    n = len(centre)
    c, s = np.cos(yaw), np.sin(yaw)
    local = v[None] * scale[:, None, :]
    world = np.empty_like(local)
    world[..., 0] = c[:, None] * local[..., 0] - s[:, None] * local[..., 1]
    world[..., 1] = s[:, None] * local[..., 0] + c[:, None] * local[..., 1]
    world[..., 2] = local[..., 2]
    world += centre[:, None, :]
    tris = f[None] + (np.arange(n) * len(v))[:, None, None]
    return world.reshape(-1, 3), tris.reshape(-1, 3)


@dataclass
class MeshParts:
    """Accumulates triangles with per-triangle albedo, reflectivity, tag and texture kind."""

    vertices: list = field(default_factory=list)
    triangles: list = field(default_factory=list)
    albedo: list = field(default_factory=list)
    reflectivity: list = field(default_factory=list)
    tag: list = field(default_factory=list)
    texture: list = field(default_factory=list)
    _count: int = 0

    def add(self, verts, tris, albedo, reflectivity, tag, texture=0, per_instance: int | None = None):
        """Add triangles; albedo/reflectivity may be per instance when ``per_instance`` triangles each."""
        nt = len(tris)
        self.vertices.append(np.asarray(verts, dtype=np.float32))
        self.triangles.append(np.asarray(tris, dtype=np.int64) + self._count)
        self._count += len(verts)
        alb = np.asarray(albedo, dtype=np.float32)
        self.albedo.append(np.repeat(alb, per_instance, axis=0) if per_instance else np.broadcast_to(alb, (nt, 3)))
        ref = np.asarray(reflectivity, dtype=np.float32)
        self.reflectivity.append(np.repeat(ref, per_instance) if per_instance else np.broadcast_to(ref, (nt,)))
        self.tag.append(np.full(nt, tag, dtype=np.uint32) if np.ndim(tag) == 0 else np.asarray(tag, np.uint32))
        self.texture.append(np.full(nt, texture, dtype=np.uint8))

    def mesh(self) -> SceneMesh:
        return SceneMesh(np.concatenate(self.vertices), np.concatenate(self.triangles).astype(np.uint32),
                         np.ascontiguousarray(np.concatenate(self.albedo)), np.concatenate(self.reflectivity),
                         np.concatenate(self.tag), np.concatenate(self.texture))


@dataclass(frozen=True)
class SceneMesh:
    vertices: np.ndarray      # (V, 3) float32
    triangles: np.ndarray     # (F, 3) uint32
    albedo: np.ndarray        # (F, 3) float32 RGB in 0..1
    reflectivity: np.ndarray  # (F,) float32 LiDAR reflectance 0..1
    tag: np.ndarray           # (F,) uint32 CARLA semantic tag
    texture: np.ndarray       # (F,) uint8: 0 plain noise, 1 facade with windows
