"""The tunnel scene: smooth walls and a ceiling that follow the road, and nothing else.

A scan of it constrains a matcher across the road and in height but not along it: the
degenerate geometry where LiDAR odometry is known to drift and the other sensors must carry the
motion. It exists to be chosen (``admbench synth kitti --scene tunnel``), so that degenerate
stretches in the synthetic data are a named condition, never an accident of the generator.
"""

from __future__ import annotations

import numpy as np

from admbench.synth.world_meshes import MeshParts

TAG_WALL = 1       # CARLA's building tag: what a tunnel wall is in CARLA-Loc's semantic LiDAR
WALL_OFFSET = 8.5  # m from the path: the road's half width plus a walkway
HEIGHT = 6.0       # m above the road


def tunnel_shell(parts: MeshParts, xyz: np.ndarray, heading: np.ndarray, rng: np.random.Generator,
                 step: int = 4) -> None:
    """Walls and ceiling along the path samples (xyz on the road, heading), every ``step`` samples."""
    xyz, heading = xyz[::step], heading[::step]
    left = np.stack([-np.sin(heading), np.cos(heading), np.zeros_like(heading)], axis=1)
    n = len(xyz)
    # Cross-section corners, road level and ceiling, left and right: (n, 4, 3).
    ring = np.stack([xyz + left * WALL_OFFSET, xyz + left * WALL_OFFSET + [0, 0, HEIGHT],
                     xyz - left * WALL_OFFSET + [0, 0, HEIGHT], xyz - left * WALL_OFFSET], axis=1)
    verts = ring.reshape(-1, 3)
    tris = []
    for a, b in ((0, 1), (1, 2), (2, 3)):      # left wall, ceiling, right wall
        i = np.arange(n - 1) * 4
        q = np.stack([i + a, i + 4 + a, i + 4 + b, i + b], axis=1)
        tris.append(np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]]))
    tris = np.concatenate(tris)
    albedo = np.array([0.62, 0.60, 0.56]) * rng.uniform(0.9, 1.1, (len(tris), 1))
    parts.add(verts, tris, albedo, rng.uniform(0.35, 0.45, len(tris)), TAG_WALL, texture=0)
