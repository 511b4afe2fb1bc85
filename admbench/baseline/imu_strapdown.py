"""A classical IMU reference: strapdown integration of a store's IMU windows with its calibration and gravity.

What it is given (from the ground truth, at frame 1, or the first frame after it whose next IMU window is valid):
the IMU's pose and velocity, and gravity's direction in the world, taken from the ground truth's acceleration
there and the accelerometer's reading there
(g = a_world - R a_measured, scaled to 9.80665 m/s^2). From there on it integrates the gyro and the accelerometer
alone (midpoint rule over each window's 16 samples), so its drift is what the IMU permits with a perfect start:
the gyro's rotation is good (its floor), the accelerometer's bias grows into position error quadratically.
A step without valid IMU data keeps the last velocity and attitude (and is counted). The frames up to the start
are the ground truth's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from admbench.errors import AdmbenchError

GRAVITY = 9.80665  #: m/s^2, standard gravity


@dataclass
class StrapdownResult:
    poses: np.ndarray      #: (N, 4, 4) T_world_body (the store's pose frame)
    invalid_steps: int     #: steps integrated without IMU data (velocity and attitude held)


def _initial_state(p: np.ndarray, r: np.ndarray, t: np.ndarray, acc1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity at frame 1 and gravity in the world, from ground-truth IMU positions of frames 0-2."""
    v01, v12 = (p[1] - p[0]) / (t[1] - t[0]), (p[2] - p[1]) / (t[2] - t[1])
    velocity = (p[2] - p[0]) / (t[2] - t[0])
    accel_world = 2.0 * (v12 - v01) / (t[2] - t[0])
    g = accel_world - r[1] @ acc1
    norm = np.linalg.norm(g)
    if not norm > 0.5 * GRAVITY:
        raise AdmbenchError(f"strapdown: the accelerometer at frame 1 does not show gravity (|g| = {norm:.2f} m/s^2)")
    return velocity, g * (GRAVITY / norm)


def strapdown(imu: np.ndarray, imu_valid: np.ndarray, times: np.ndarray, gt: np.ndarray,
              T_pose_imu: np.ndarray) -> StrapdownResult:
    """Integrate (N, 16, 6) IMU windows (window k spans [t_{k-1}, t_k], IMU frame) into (N, 4, 4) poses.

    ``gt`` (N, 4, 4): ground-truth poses (only frames 0-2 are read: the start); ``T_pose_imu``: the IMU in the
    pose frame (KITTI: T_cam0_imu; identity where the pose is the IMU's).
    """
    n = len(gt)
    if n < 3:
        raise AdmbenchError(f"strapdown: a sequence needs at least 3 frames, this one has {n}")
    T_imu = gt @ T_pose_imu                      # ground-truth IMU poses in the world
    p0, r0 = T_imu[:, :3, 3], T_imu[:, :3, :3]
    samples = np.asarray(imu, dtype=np.float64)
    valid = np.asarray(imu_valid, dtype=bool)
    usable = np.flatnonzero(valid[2:])
    if not len(usable):
        raise AdmbenchError("strapdown: no valid IMU window after frame 1 to start from")
    k0 = 2 + int(usable[0])    # the start: frame k0 - 1, the first whose next window is valid (normally frame 1)
    acc = samples[k0, 0, 3:]   # the sample at t_{k0-1} (window k0 starts there)
    sl = slice(k0 - 2, k0 + 1)
    velocity, g = _initial_state(p0[sl], r0[sl], np.asarray(times[sl], dtype=np.float64), acc)
    out = np.repeat(np.eye(4)[None], n, axis=0)
    out[:k0] = T_imu[:k0]
    R, p, v = r0[k0 - 1].copy(), p0[k0 - 1].copy(), velocity.copy()
    invalid = 0
    for k in range(k0, n):
        dt_step = float(times[k] - times[k - 1])
        if not valid[k]:
            invalid += 1
            p = p + v * dt_step
        else:
            w, a = samples[k, :, :3], samples[k, :, 3:]
            dt = dt_step / (len(w) - 1)
            for i in range(len(w) - 1):
                wm, am = 0.5 * (w[i] + w[i + 1]), 0.5 * (a[i] + a[i + 1])
                dR = Rotation.from_rotvec(wm * dt).as_matrix()
                R_mid = R @ Rotation.from_rotvec(0.5 * wm * dt).as_matrix()
                acc = R_mid @ am + g
                p = p + v * dt + 0.5 * acc * dt * dt
                v = v + acc * dt
                R = R @ dR
        out[k, :3, :3], out[k, :3, 3] = R, p
    return StrapdownResult(out @ np.linalg.inv(T_pose_imu), invalid)


def strapdown_sequence(view, dataset: str | None) -> StrapdownResult:
    """Strapdown on one store sequence (`admbench.store` view) with its own calibration."""
    if "imu" not in view:
        raise AdmbenchError(f"sequence {view.name!r} has no IMU array")
    valid = view.read("imu_valid").astype(bool) if "imu_valid" in view else np.ones(len(view), bool)
    return strapdown_from_arrays(view, dataset, view.read("imu"), valid)


def strapdown_from_arrays(view, dataset: str | None, imu: np.ndarray, valid: np.ndarray) -> StrapdownResult:
    """Strapdown of given IMU windows (e.g. degraded ones) with a store sequence's calibration, times and start."""
    from admbench.windows.gyro_prior import imu_orientation_in_pose_frame

    attrs = dict(view.attrs)
    T = np.eye(4)
    if "T_cam0_imu" in attrs:
        T = np.asarray(attrs["T_cam0_imu"], dtype=np.float64)
    else:
        T[:3, :3] = imu_orientation_in_pose_frame(dataset, attrs)
    return strapdown(imu, valid, view.read("time"), view.read("pose"), T)
