"""Pinhole colour camera by ray casting: one ray per pixel, Lambert + ambient shading, cast shadows,
procedural surface texture and sky, so consecutive images carry real parallax and flow cues."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from admbench.synth.common import rotate
from admbench.synth.raycast import CastScene, cast, occluded

SKY_HORIZON = np.array([0.86, 0.88, 0.91])
SKY_ZENITH = np.array([0.42, 0.60, 0.86])
GLASS = np.array([0.14, 0.17, 0.21])
SHADOW_REACH = 45.0  # m


@dataclass(frozen=True)
class Render:
    rgb: np.ndarray    # (H, W, 3) float in 0..1, linear-ish display values
    depth: np.ndarray  # (H, W) distance along the ray in m, inf for sky


def pixel_rays(K: np.ndarray, width: int, height: int) -> np.ndarray:
    """Unit ray directions (H*W, 3) in the OpenCV camera frame (x right, y down, z forward), pixel centres at
    integers."""
    u, v = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    d = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u)], axis=-1).reshape(-1, 3)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


_NOISE = np.random.default_rng(20110926).random((3, 256, 256)).astype(np.float32)
"""Fixed value-noise tables (seeded constant, part of the renderer, not of the world)."""


def _noise(points: np.ndarray, cell: float, table: int) -> np.ndarray:
    """Value noise in [0, 1): a fixed random table looked up by the integer cell of each point."""
    c = np.floor(points / cell).astype(np.int64)
    return _NOISE[table][(c[:, 0] + 131 * c[:, 2]) & 255, (c[:, 1] - 71 * c[:, 2]) & 255]


def texture(points: np.ndarray, normal: np.ndarray, kind: np.ndarray, albedo: np.ndarray) -> np.ndarray:
    """Albedo modulated by two octaves of value noise, plus window grids on facades."""
    coarse = _noise(points, 0.45, 0)
    fine = _noise(points, 0.09, 1)
    out = albedo * (0.71 + 0.30 * coarse + 0.14 * fine)[:, None]
    facade = np.nonzero(kind == 1)[0]
    if len(facade):
        n = normal[facade]
        tangent = np.stack([-n[:, 1], n[:, 0]], axis=1)
        tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-6)
        u = np.mod(np.einsum("ij,ij->i", points[facade, :2], tangent) / 3.0, 1.0)
        z = np.mod(points[facade, 2] / 3.2, 1.0)
        win = (u > 0.25) & (u < 0.72) & (z > 0.35) & (z < 0.82) & (np.abs(n[:, 2]) < 0.5)
        wi = facade[win]
        out[wi] = GLASS * (0.8 + 0.4 * coarse[wi])[:, None]
    return out


def render(scene: CastScene, T_world_cam: np.ndarray, K: np.ndarray, width: int, height: int, sun: np.ndarray,
           rays_cam: np.ndarray | None = None, shadows: bool = True) -> Render:
    """Image of an OpenCV-convention camera with pose T_world_cam in ``scene`` (world.scene_at(t));
    ``sun`` is the unit direction to the sun."""
    d_cam = pixel_rays(K, width, height) if rays_cam is None else rays_cam
    d = rotate(d_cam.astype(np.float32, copy=False), T_world_cam[:3, :3].astype(np.float32))
    o = T_world_cam[:3, 3].astype(np.float32)
    hits = cast(scene, o, d)
    idx = hits.index
    rgb = np.empty((len(d), 3), dtype=np.float32)
    miss = np.nonzero(~np.isfinite(hits.t))[0]
    if len(miss):
        elev = np.sqrt(np.clip(d[miss, 2], 0.0, 1.0))
        rgb[miss] = SKY_HORIZON.astype(np.float32) + (SKY_ZENITH - SKY_HORIZON).astype(np.float32) * elev[:, None]
    if len(idx):
        t = hits.t[idx].astype(np.float32)
        dh = d[idx]
        p = o + t[:, None] * dh
        n = hits.normal
        back = np.einsum("ij,ij->i", n, dh) > 0
        n[back] *= -1.0
        sun32 = sun.astype(np.float32)
        lit = np.clip(np.einsum("ij,j->i", n, sun32), 0.0, 1.0)
        if shadows:
            li = np.nonzero(lit > 0)[0]
            if len(li):
                # Occluders beyond SHADOW_REACH m towards the sun are ignored: the tallest buildings (20 m)
                # cast shadows shorter than that at the sun elevations used (>= 25 deg) near their base.
                sun_rays = np.broadcast_to(sun32, (len(li), 3))
                lit[li[occluded(scene, p[li] + 0.02 * n[li], sun_rays, SHADOW_REACH)]] = 0.0
        alb = texture(p, n, hits.texture, hits.albedo)
        col = alb * (0.38 + 0.85 * lit)[:, None]
        haze = (1.0 - np.exp(-t / 900.0))[:, None]   # aerial perspective
        col += (SKY_HORIZON.astype(np.float32) - col) * haze
        rgb[idx] = col
    return Render(np.clip(rgb, 0.0, 1.0).reshape(height, width, 3), hits.t.reshape(height, width))


_GAMMA_LUT = (np.linspace(0, 1, 4096) ** (1 / 2.2) * 255.0 + 0.5).astype(np.uint8)


def to_bgr8(rgb: np.ndarray) -> np.ndarray:
    """Float RGB 0..1 -> 8-bit BGR (what cv2.imwrite expects); gamma 1/2.2 for display."""
    return np.ascontiguousarray(_GAMMA_LUT[(np.clip(rgb, 0, 1) * 4095 + 0.5).astype(np.int32)][..., ::-1])
