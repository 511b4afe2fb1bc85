"""Per-frame errors of a predicted trajectory, to see where along a drive it goes wrong.

Both trajectories are rebased at their first pose (the raw ATE's convention), so frame k's position error is
what the raw ATE averages; the step errors are the RPE over one frame (evo's definition, delta = 1 frame):
the translation (m) and rotation (deg) of ``inv(gt_{k-1,k}) @ pred_{k-1,k}``. Frame 0 has no step (NaN).
"""

from __future__ import annotations

import numpy as np

from admbench.geometry.se3 import invert, relative_motions, so3_geodesic


def frame_errors(gt: np.ndarray, pred: np.ndarray) -> dict[str, np.ndarray]:
    """{name: (N,) values}: ``position_m``, ``rpe_translation_m``, ``rpe_rotation_deg``."""
    gt, pred = np.asarray(gt, np.float64), np.asarray(pred, np.float64)
    if gt.shape != pred.shape:
        raise ValueError(f"ground truth has {len(gt)} poses, the prediction {len(pred)}")
    n = len(gt)
    rebased_gt = invert(gt[0]) @ gt
    rebased_pred = invert(pred[0]) @ pred
    out = {"position_m": np.linalg.norm(rebased_pred[:, :3, 3] - rebased_gt[:, :3, 3], axis=1),
           "rpe_translation_m": np.full(n, np.nan), "rpe_rotation_deg": np.full(n, np.nan)}
    if n > 1:
        step = invert(relative_motions(gt)) @ relative_motions(pred)
        out["rpe_translation_m"][1:] = np.linalg.norm(step[:, :3, 3], axis=1)
        out["rpe_rotation_deg"][1:] = np.degrees(so3_geodesic(np.eye(3), step[:, :3, :3]))
    return out
