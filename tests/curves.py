"""Synthetic trajectories for eval tests: they curve, so SE(3) alignment (Umeyama) is defined."""

from __future__ import annotations

import numpy as np

from admbench.geometry.se3 import euler_to_matrix, make_pose


def curve(n: int, seed: int = 0, noise: float = 0.0) -> np.ndarray:
    """A curving 1 m/frame path in the KITTI camera frame, positions optionally jittered."""
    rng = np.random.default_rng(seed)
    yaw = np.cumsum(np.full(n, 0.01))
    rot = euler_to_matrix(np.stack([np.zeros(n), yaw, np.zeros(n)], 1))
    pos = np.cumsum(np.stack([np.sin(yaw), np.zeros(n), np.cos(yaw)], 1), axis=0)
    pos += rng.normal(0, noise, pos.shape)
    return make_pose(rot, pos)
