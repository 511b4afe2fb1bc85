"""One ray-casting call per sensor reading against the static scene (plus the moving cars at that instant)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d

from admbench.synth.world import World


@dataclass
class Hits:
    """Per-ray results. ``index`` lists the rays that hit; the property arrays are given for those rays only."""

    t: np.ndarray             # (N,) distance along the unit ray, inf where nothing was hit
    index: np.ndarray         # (M,) indices of the rays that hit
    normal: np.ndarray        # (M, 3) unit surface normal (world), as the caster reports it
    albedo: np.ndarray        # (M, 3)
    reflectivity: np.ndarray  # (M,)
    tag: np.ndarray           # (M,) uint32 CARLA semantic tag
    texture: np.ndarray       # (M,) uint8 texture kind
    velocity: np.ndarray      # (M, 3) world velocity of the hit surface (0 for static structure)

    @property
    def hit(self) -> np.ndarray:
        return np.isfinite(self.t)


def _cast(scene, rays: o3d.core.Tensor):
    r = scene.cast_rays(rays)
    return r["t_hit"].numpy(), r["primitive_ids"].numpy(), r["primitive_normals"].numpy()


def cast(world: World, origins: np.ndarray, dirs: np.ndarray, time: float | None, dynamic=None) -> Hits:
    """Cast unit rays (N, 3) from origins (N, 3) or (3,); ``dynamic`` is world.dynamic_scene(time) or None."""
    rays = np.empty((len(dirs), 6), dtype=np.float32)
    rays[:, :3] = origins
    rays[:, 3:] = dirs
    rays_t = o3d.core.Tensor(rays)
    t, prim, normal = _cast(world.scene, rays_t)
    source = np.zeros(len(t), dtype=np.uint8)
    if dynamic is not None:
        scene, dm, tri_vel = dynamic
        t2, prim2, normal2 = _cast(scene, rays_t)
        closer = t2 < t
        if closer.any():
            t = np.where(closer, t2, t)
            prim = np.where(closer, prim2, prim)
            normal = np.where(closer[:, None], normal2, normal)
            source = closer.astype(np.uint8)
    index = np.nonzero(np.isfinite(t))[0]
    p = prim[index].astype(np.int64)
    src = source[index]
    m = world.static
    albedo, refl, tag, tex = m.albedo[np.where(src, 0, p)], m.reflectivity[np.where(src, 0, p)], \
        m.tag[np.where(src, 0, p)], m.texture[np.where(src, 0, p)]
    vel = np.zeros((len(index), 3), dtype=np.float32)
    if src.any():
        sel = src.astype(bool)
        _, dm, tri_vel = dynamic
        q = p[sel]
        albedo[sel], refl[sel], tag[sel], tex[sel], vel[sel] = dm.albedo[q], dm.reflectivity[q], dm.tag[q], dm.texture[q], tri_vel[q]
    return Hits(t.astype(np.float64), index, normal[index], albedo, refl, tag, tex, vel)


def occluded(world: World, origins: np.ndarray, dirs: np.ndarray, dynamic=None, max_distance: float = np.inf) -> np.ndarray:
    """Any-hit test (cheaper than a closest-hit cast): True where something lies within max_distance along the ray."""
    rays = np.empty((len(dirs), 6), dtype=np.float32)
    rays[:, :3] = origins
    rays[:, 3:] = dirs
    rays_t = o3d.core.Tensor(rays)
    hit = world.scene.test_occlusions(rays_t, tfar=max_distance).numpy().astype(bool)
    if dynamic is not None:
        hit |= dynamic[0].test_occlusions(rays_t, tfar=max_distance).numpy().astype(bool)
    return hit
