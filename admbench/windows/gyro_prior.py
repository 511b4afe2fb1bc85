"""The gyro's rotation per step, in the axes the targets are learnt in: the physics prior of `model.imu_prior`.

A step's 16 IMU samples span [t_{k-1}, t_k] at equal spacing; integrating their angular rate (midpoint rule,
one exponential map per interval) gives the IMU's rotation over the step, R_imu. The store's calibration turns
it into the targets' axes: R = A R_imu A^T with A = C^T R_pose_imu, where R_pose_imu is the IMU's orientation
in the dataset's pose frame (KITTI: T_cam0_imu; CARLA-Loc: the pose *is* the IMU's; a bag: T_body_imu) and C the
rotation from the common body axes to the pose axes (`admbench.windows.motion_frame`). The model then learns only
what the gyro misses (its bias and noise, the calibration's error) instead of the whole rotation.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from admbench.errors import AdmbenchError


def imu_orientation_in_pose_frame(dataset: str | None, attrs: Mapping[str, Any]) -> np.ndarray:
    """R_pose_imu (3, 3) of a sequence from its store attributes: KITTI's T_cam0_imu, a bag's T_body_imu; a store
    with neither has its pose on the IMU (CARLA-Loc's convention), except KITTI, whose cam0 pose is not."""
    if "T_cam0_imu" in attrs:
        return np.asarray(attrs["T_cam0_imu"], dtype=np.float64)[:3, :3]
    extrinsics = attrs.get("extrinsics") or {}
    if isinstance(extrinsics, Mapping) and "T_body_imu" in extrinsics:
        return np.asarray(extrinsics["T_body_imu"], dtype=np.float64)[:3, :3]
    if dataset == "kitti":
        raise AdmbenchError("the KITTI sequence has no T_cam0_imu (no raw drive's calib_imu_to_velo.txt): the IMU's "
                            "orientation in the cam0 pose frame is unknown, and model.imu_prior=gyro needs it")
    return np.eye(3)


def integrate_gyro(imu: np.ndarray, step_seconds: np.ndarray) -> np.ndarray:
    """(T, N, 6) IMU windows in the IMU frame and (T,) step durations -> (T, 3, 3) rotations R_{k-1,k}."""
    imu = np.asarray(imu, dtype=np.float64)
    t, n = imu.shape[:2]
    gyro = imu[..., :3]
    dt = np.asarray(step_seconds, dtype=np.float64).reshape(t, 1, 1) / (n - 1)
    increments = Rotation.from_rotvec((0.5 * (gyro[:, :-1] + gyro[:, 1:]) * dt).reshape(-1, 3)).as_matrix()
    increments = increments.reshape(t, n - 1, 3, 3)
    out = np.broadcast_to(np.eye(3), (t, 3, 3)).copy()
    for i in range(n - 1):  # right-multiplied: each increment is expressed in the frame reached so far
        out = out @ increments[:, i]
    return out


def gyro_rotations(imu: np.ndarray, times: np.ndarray, valid: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """The prior for T steps: (T, 3, 3) float32 in the targets' axes (``axes`` = A); identity where the IMU is
    invalid (then the model predicts the whole rotation, as without the prior).

    ``times`` are the T+1 frame times of the window; ``valid`` the steps' IMU flags.
    """
    steps = np.diff(np.asarray(times, dtype=np.float64))
    r = integrate_gyro(imu, steps)
    r = axes @ r @ axes.T
    r[~np.asarray(valid, dtype=bool)] = np.eye(3)
    return r.astype(np.float32)
