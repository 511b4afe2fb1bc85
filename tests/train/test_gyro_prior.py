"""The gyro prior (`model.imu_prior: gyro`): the integration, the calibration's axes, and the model's composition."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from admbench.errors import ConfigError, InputError
from admbench.geometry import torch_se3
from admbench.models.config import ModelConfig
from admbench.models.model import ADMFusion
from admbench.windows.gyro_prior import gyro_rotations, imu_orientation_in_pose_frame, integrate_gyro


def test_constant_rate_integrates_to_its_exponential():
    w = np.array([0.1, -0.3, 0.7])
    imu = np.zeros((2, 16, 6))
    imu[..., :3] = w
    r = integrate_gyro(imu, np.array([0.1, 0.2]))
    for k, dt in enumerate((0.1, 0.2)):
        np.testing.assert_allclose(r[k], Rotation.from_rotvec(w * dt).as_matrix(), atol=1e-12)


def test_a_varying_rate_matches_fine_integration():
    """Midpoint rule on 16 samples vs 1600 sub-steps of the same (linear) rate: close to second order."""
    t = np.linspace(0.0, 0.1, 16)
    rate = np.stack([0.2 + 3 * t, -1.0 + 5 * t, 0.5 * np.ones_like(t)], axis=1)
    imu = np.zeros((1, 16, 6))
    imu[0, :, :3] = rate
    fine_t = np.linspace(0.0, 0.1, 1601)
    fine = np.stack([0.2 + 3 * fine_t, -1.0 + 5 * fine_t, 0.5 * np.ones_like(fine_t)], axis=1)
    ref = np.eye(3)
    for a, b in zip(fine[:-1], fine[1:]):
        ref = ref @ Rotation.from_rotvec(0.5 * (a + b) * (0.1 / 1600)).as_matrix()
    err = Rotation.from_matrix(integrate_gyro(imu, np.array([0.1]))[0].T @ ref).magnitude()
    assert err < 1e-5


def test_axes_conjugate_and_invalid_steps_are_identity():
    a = Rotation.from_euler("zyx", [90, 0, -90], degrees=True).as_matrix()
    imu = np.zeros((3, 16, 6))
    imu[..., 2] = 0.5   # yaw rate about the IMU's z
    r = gyro_rotations(imu, np.array([0.0, 0.1, 0.2, 0.3]), np.array([True, False, True]), a)
    np.testing.assert_allclose(r[0], a @ Rotation.from_rotvec([0, 0, 0.05]).as_matrix() @ a.T, atol=1e-6)
    np.testing.assert_array_equal(r[1], np.eye(3, dtype=np.float32))
    assert r.dtype == np.float32


def test_imu_orientation_from_store_attributes():
    t = np.eye(4)
    t[:3, :3] = Rotation.from_euler("z", 30, degrees=True).as_matrix()
    np.testing.assert_array_equal(imu_orientation_in_pose_frame("kitti", {"T_cam0_imu": t.tolist()}), t[:3, :3])
    np.testing.assert_array_equal(imu_orientation_in_pose_frame("carla-loc", {}), np.eye(3))
    np.testing.assert_array_equal(imu_orientation_in_pose_frame("fake", {}), np.eye(3))
    np.testing.assert_array_equal(
        imu_orientation_in_pose_frame("rosbag", {"extrinsics": {"T_body_imu": t.tolist()}}), t[:3, :3])
    with pytest.raises(Exception, match="T_cam0_imu"):
        imu_orientation_in_pose_frame("kitti", {})


def _model(prior: str) -> ADMFusion:
    torch.manual_seed(0)
    return ADMFusion(dict(sensors=["imu"], d_model=8, heads=2, imu_hidden=8, mamba_d_state=4, expert_hidden=8,
                          router_hidden=8, ffn_hidden=8, head_hidden=8, imu_prior=prior, head_init_scale=1e-6))


def test_a_fresh_model_with_the_prior_predicts_the_gyro_rotation():
    """Heads start near zero, so the untrained model's rotation is the gyro's (the prior carries it)."""
    rot = torch.from_numpy(Rotation.from_rotvec(np.random.default_rng(0).normal(0, 0.05, (6, 3)))
                           .as_matrix().astype(np.float32)).reshape(2, 3, 3, 3)
    batch = {"imu": torch.randn(2, 3, 16, 6), "gyro_rotation": rot,
             "valid": {"imu": torch.tensor([[True, True, False], [True, True, True]])}}
    euler = _model("gyro")(batch)["euler"]
    got = torch_se3.euler_to_matrix(euler)
    assert torch.allclose(got[0, :2], rot[0, :2], atol=1e-5) and torch.allclose(got[1], rot[1], atol=1e-5)
    assert torch.allclose(got[0, 2], torch.eye(3), atol=1e-5)   # an invalid IMU step: no prior
    plain = _model("none")(batch)["euler"]
    assert plain.abs().max() < 1e-4   # without the prior the same start predicts no rotation


def test_the_prior_needs_the_imu_and_its_rotations():
    assert ModelConfig.from_dict({"sensors": ["lidar"], "imu_prior": "gyro"}).imu_prior == "gyro"  # no IMU: no prior
    with pytest.raises(ConfigError, match="imu_prior"):
        ModelConfig.from_dict({"imu_prior": "gyro-ish"})
    with pytest.raises(InputError, match="gyro_rotation"):
        _model("gyro")({"imu": torch.randn(1, 2, 16, 6)})


def test_a_mirrored_window_gets_the_mirrored_prior(tmp_path):
    """Mirroring reflects the gyro prior as it reflects the targets: M R M of the unmirrored window's."""
    from admbench.config.data import Augment
    from admbench.geometry.se3 import MIRROR_Y
    from admbench.windows.dataset import WindowDataset
    from tests.train.fake_store import make_fake_store

    store = make_fake_store(tmp_path / "s.zarr", {"a": "train"}, frames=30)
    plain = WindowDataset([store], ["imu"], window=5, stride=5)
    mirrored = WindowDataset([store], ["imu"], window=5, stride=5, augment=Augment(mirror_prob=1.0))
    a, b = plain[1], mirrored[1]
    want = MIRROR_Y @ a["inputs"]["gyro_rotation"].numpy() @ MIRROR_Y
    np.testing.assert_allclose(b["inputs"]["gyro_rotation"].numpy(), want, atol=1e-6)
    np.testing.assert_allclose(b["target"].numpy()[:, :3, :3], MIRROR_Y @ a["target"].numpy()[:, :3, :3] @ MIRROR_Y,
                               atol=1e-6)
