"""The IMU strapdown reference: exact IMU data of a known drive integrate back to that drive."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from admbench.baseline.imu_strapdown import GRAVITY, strapdown
from admbench.errors import AdmbenchError


def circle_drive(n: int = 120, rate: float = 10.0, speed: float = 8.0, yaw_rate: float = 0.2, tilt_deg: float = 3.0):
    """A level circle in a world whose z is tilted by ``tilt_deg`` from up (gravity is not the world's -z), sampled
    as ground-truth poses at ``rate`` Hz and as noise-free IMU windows of 16 samples per step."""
    tilt = Rotation.from_euler("x", tilt_deg, degrees=True).as_matrix()
    g_world = tilt @ np.array([0.0, 0.0, -GRAVITY])

    def state(t):
        yaw = yaw_rate * t
        r = tilt @ Rotation.from_euler("z", yaw).as_matrix()
        radius = speed / yaw_rate
        p = tilt @ np.array([radius * np.sin(yaw), radius * (1 - np.cos(yaw)), 0.0])
        a_world = tilt @ (speed * yaw_rate * np.array([-np.sin(yaw), np.cos(yaw), 0.0]))
        return r, p, a_world

    times = np.arange(n) / rate
    poses = np.repeat(np.eye(4)[None], n, axis=0)
    imu = np.zeros((n, 16, 6))
    for k, t in enumerate(times):
        r, p, _ = state(t)
        poses[k, :3, :3], poses[k, :3, 3] = r, p
        for i, ti in enumerate(np.linspace(t - 1 / rate, t, 16)):
            ri, _, ai = state(ti)
            imu[k, i, :3] = [0.0, 0.0, yaw_rate]
            imu[k, i, 3:] = ri.T @ (ai - g_world)
    return poses, imu, times


def test_exact_imu_data_integrate_back_to_the_drive():
    poses, imu, times = circle_drive()
    valid = np.ones(len(poses), bool)
    valid[0] = False   # as in a store: no window ends at frame 0
    mount = np.eye(4)
    mount[:3, :3] = Rotation.from_euler("zyx", [90, 0, -90], degrees=True).as_matrix()   # a KITTI-like cam0
    gt = poses @ np.linalg.inv(mount)   # the pose frame is the camera's; T_pose_imu = mount
    res = strapdown(imu, valid, times, gt, mount)
    err = np.linalg.norm(res.poses[:, :3, 3] - gt[:, :3, 3], axis=1)
    assert res.invalid_steps == 0
    assert err.max() < 0.05, err.max()   # 95 m of circle; the start's finite differences cost a few cm
    rot = Rotation.from_matrix(np.einsum("nji,njk->nik", res.poses[:, :3, :3], gt[:, :3, :3])).magnitude()
    assert rot.max() < 1e-6


def test_a_biased_accelerometer_drifts_quadratically():
    poses, imu, times = circle_drive()
    imu[..., 3] += 0.05   # m/s^2 on the forward axis
    res = strapdown(imu, np.ones(len(poses), bool), times, poses, np.eye(4))
    err = np.linalg.norm(res.poses[:, :3, 3] - poses[:, :3, 3], axis=1)
    t = times[-1] - times[1]
    assert 0.2 * 0.5 * 0.05 * t * t < err[-1] < 2.0 * 0.5 * 0.05 * t * t


def test_the_start_moves_to_the_first_valid_window_and_needs_one():
    poses, imu, times = circle_drive(n=40)
    valid = np.ones(40, bool)
    valid[:5] = False
    res = strapdown(imu, valid, times, poses, np.eye(4))
    np.testing.assert_array_equal(res.poses[:4], poses[:4])   # the ground truth up to the start (frame 4)
    assert np.linalg.norm(res.poses[-1, :3, 3] - poses[-1, :3, 3]) < 0.05
    with pytest.raises(AdmbenchError, match="no valid IMU window"):
        strapdown(imu, np.zeros(40, bool), times, poses, np.eye(4))
