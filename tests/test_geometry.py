"""The shared geometry: conventions of DESIGN §2 and numpy/torch agreement."""

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from admbench.geometry import se3
from admbench.geometry import torch_se3 as tse3


def random_poses(n, seed=0):
    rng = np.random.default_rng(seed)
    rot = Rotation.random(n, random_state=seed).as_matrix()
    return se3.make_pose(rot, rng.normal(size=(n, 3)) * 5)


def test_euler_convention_matches_zyx_intrinsic():
    euler = np.array([[0.1, -0.4, 2.5], [-1.0, 0.3, -3.0]])
    expected = Rotation.from_euler("ZYX", euler[:, ::-1]).as_matrix()  # Rz(psi) Ry(theta) Rx(phi)
    np.testing.assert_allclose(se3.euler_to_matrix(euler), expected, atol=1e-14)
    np.testing.assert_allclose(se3.matrix_to_euler(expected), euler, atol=1e-12)


def test_single_axis_rotations_follow_the_right_hand():
    rz = se3.euler_to_matrix(np.array([0, 0, np.pi / 2]))
    np.testing.assert_allclose(rz @ [1, 0, 0], [0, 1, 0], atol=1e-15)  # yaw +90 deg: x -> y
    rx = se3.euler_to_matrix(np.array([np.pi / 2, 0, 0]))
    np.testing.assert_allclose(rx @ [0, 1, 0], [0, 0, 1], atol=1e-15)  # roll +90 deg: y -> z


def test_invert_compose_and_relative_accumulate_roundtrip():
    poses = random_poses(20)
    np.testing.assert_allclose(se3.compose(poses, se3.invert(poses)), np.broadcast_to(np.eye(4), poses.shape),
                               atol=1e-12)
    rel = se3.relative_motions(poses)
    np.testing.assert_allclose(rel[3], np.linalg.inv(poses[3]) @ poses[4], atol=1e-12)
    np.testing.assert_allclose(se3.accumulate(rel, poses[0]), poses, atol=1e-10)


def test_geodesic_equals_rotation_angle_including_tiny_and_large_angles():
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    for angle in [1e-9, 1e-4, 0.5, 3.0, np.pi - 1e-6]:
        rot = Rotation.from_rotvec(axis * angle).as_matrix()
        assert se3.so3_geodesic(np.eye(3), rot) == pytest.approx(angle, rel=1e-6, abs=1e-15)


def test_is_rotation_rejects_scaled_and_reflected():
    rot = Rotation.random(random_state=1).as_matrix()
    assert se3.is_rotation(rot)
    assert not se3.is_rotation(rot * 1.01)
    assert not se3.is_rotation(rot @ np.diag([1, 1, -1]))


def test_torch_matches_numpy():
    poses = random_poses(12, seed=3)
    euler = np.random.default_rng(2).uniform(-1.2, 1.2, size=(12, 3))
    t64 = torch.from_numpy(euler)
    np.testing.assert_allclose(tse3.euler_to_matrix(t64).numpy(), se3.euler_to_matrix(euler), atol=1e-12)
    np.testing.assert_allclose(tse3.matrix_to_euler(torch.from_numpy(poses[:, :3, :3])).numpy(),
                               se3.matrix_to_euler(poses[:, :3, :3]), atol=1e-9)
    rel = se3.relative_motions(poses)
    np.testing.assert_allclose(tse3.relative_motions(torch.from_numpy(poses)).numpy(), rel, atol=1e-9)
    np.testing.assert_allclose(tse3.accumulate(torch.from_numpy(rel), torch.from_numpy(poses[0])).numpy(), poses,
                               atol=1e-9)
    np.testing.assert_allclose(tse3.invert(torch.from_numpy(poses)).numpy(), se3.invert(poses), atol=1e-12)
    geo_np = se3.so3_geodesic(poses[:-1, :3, :3], poses[1:, :3, :3])
    geo_t = tse3.so3_geodesic(torch.from_numpy(poses[:-1, :3, :3]), torch.from_numpy(poses[1:, :3, :3]))
    np.testing.assert_allclose(geo_t.numpy(), geo_np, atol=1e-9)
    # float32, as the model runs: 1e-6
    rel32 = torch.from_numpy(rel).float()
    np.testing.assert_allclose(tse3.accumulate(rel32[:4]).numpy(), se3.accumulate(rel[:4]), atol=1e-5)
    np.testing.assert_allclose(tse3.euler_to_matrix(t64.float()).numpy(), se3.euler_to_matrix(euler), atol=1e-6)


def test_torch_geodesic_has_finite_gradient_at_identity():
    euler = torch.zeros(3, requires_grad=True)
    angle = tse3.so3_geodesic(torch.eye(3), tse3.euler_to_matrix(euler))
    angle.backward()
    assert torch.isfinite(euler.grad).all()
