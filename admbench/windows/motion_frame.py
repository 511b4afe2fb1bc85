"""One body convention for learning relative motion across datasets.

KITTI's ground truth is the rectified cam0 pose (x right, y down, z forward) and CARLA-Loc's the
vehicle pose (x forward, y left, z up), so the same forward drive is +z in one dataset and +x in the
other: a model pretrained on CARLA-Loc would start fine-tuning on KITTI with targets in another frame.
Training targets are therefore expressed in one body convention, x forward, y left, z up (the
vehicle / IMU convention): rel_B = C^T rel_P C with C the rotation from the body axes to the dataset's
pose axes. Predictions are converted back (rel_P = C rel_B C^T) before a trajectory is written, so every
dataset's trajectories stay in its own convention. ``data.motion_frame: native`` turns it off.
"""

from __future__ import annotations

import numpy as np

from admbench.config.data import MOTION_FRAMES, DataConfig
from admbench.config.fields import default_of
from admbench.errors import ConfigError

#: columns = the body's x (forward), y (left), z (up) axes in the dataset's pose frame
POSE_FRAME_ROTATION = {
    "kitti": np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]),   # cam0: x right, y down, z fwd
    "carla-loc": np.eye(3),                                                       # already x fwd, y left, z up
}
MODES = MOTION_FRAMES


def pose_frame_rotation(dataset: str | None, mode: str = default_of(DataConfig, "motion_frame")) -> np.ndarray:
    """C for a store's dataset (identity for ``native`` or a dataset whose poses are already body-frame)."""
    if mode not in MODES:
        raise ConfigError(f"data.motion_frame must be one of {', '.join(MODES)}, got {mode!r}")
    if mode == "native":
        return np.eye(3)
    return POSE_FRAME_ROTATION.get(str(dataset), np.eye(3))


def to_body(rel: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Relative motions (..., 4, 4) in the dataset's pose frame -> the common body convention."""
    T = np.eye(4)
    T[:3, :3] = C
    return (np.linalg.inv(T) @ rel @ T).astype(rel.dtype)


def from_body(rel: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Inverse of :func:`to_body`: predicted body-frame motions back to the dataset's pose frame."""
    T = np.eye(4)
    T[:3, :3] = C
    return (T @ rel @ np.linalg.inv(T)).astype(rel.dtype)
