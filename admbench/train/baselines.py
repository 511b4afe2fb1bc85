"""Predictions without learning, the bar a trained model has to clear.

- zero motion: the vehicle never moves (t_rel = 100 % by construction);
- constant velocity: every step is the mean ground-truth relative motion of the training windows
  (mean forward speed and mean turn rate of the training set), i.e. a model that learned the prior only.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from admbench.geometry.se3 import accumulate, make_pose, relative_motions


def zero_motion(gt: np.ndarray) -> np.ndarray:
    """Every pose equals the first ground-truth pose."""
    return np.repeat(gt[:1], len(gt), axis=0)


def mean_motion(train_poses: list[np.ndarray]) -> np.ndarray:
    """Mean relative motion (translation mean, rotation as the mean rotation vector) over training sequences."""
    rel = np.concatenate([relative_motions(p) for p in train_poses])
    rotvec = Rotation.from_matrix(rel[:, :3, :3]).as_rotvec().mean(axis=0)
    return make_pose(Rotation.from_rotvec(rotvec).as_matrix(), rel[:, :3, 3].mean(axis=0))


def constant_velocity(gt: np.ndarray, step: np.ndarray) -> np.ndarray:
    """Chain the same relative motion ``step`` from the first ground-truth pose."""
    return accumulate(np.repeat(step[None], len(gt) - 1, axis=0), gt[0])
