"""SE(3) / SO(3) in numpy, float64, batched over leading axes.

Conventions (DESIGN §2): a pose is a 4x4 ``T_world_body``; the relative motion at step k is
``inv(T_{k-1}) @ T_k`` (body frame at k-1); Euler angles (phi, theta, psi) mean
``R = Rz(psi) @ Ry(theta) @ Rx(phi)`` (OXTS convention).
"""

from __future__ import annotations

import numpy as np

MIRROR_Y = np.diag([1.0, -1.0, 1.0])
"""Reflection in the x-z plane: y-right <-> y-left axes (CARLA's frames) and the left-right mirror augmentation."""


def make_pose(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Stack rotations (..., 3, 3) and translations (..., 3) into poses (..., 4, 4)."""
    rotation = np.asarray(rotation, dtype=np.float64)
    translation = np.asarray(translation, dtype=np.float64)
    shape = np.broadcast_shapes(rotation.shape[:-2], translation.shape[:-1])
    pose = np.zeros(shape + (4, 4))
    pose[..., :3, :3] = rotation
    pose[..., :3, 3] = translation
    pose[..., 3, 3] = 1.0
    return pose


def nearest_rigid(pose: np.ndarray) -> np.ndarray:
    """One pose (4, 4) with its rotation projected onto SO(3) (SVD), so rebasing on it does not spread rounding
    (a pose printed with 9 decimals has a diagonal of 0.99999994)."""
    u, _, vt = np.linalg.svd(pose[:3, :3])
    out = np.array(pose, dtype=np.float64)
    out[:3, :3] = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
    return out


def invert(pose: np.ndarray) -> np.ndarray:
    """Exact rigid inverse [R^T | -R^T t] (no general matrix inverse, so no round-off drift)."""
    pose = np.asarray(pose, dtype=np.float64)
    rot_t = np.swapaxes(pose[..., :3, :3], -1, -2)
    return make_pose(rot_t, -np.einsum("...ij,...j->...i", rot_t, pose[..., :3, 3]))


def compose(*poses: np.ndarray) -> np.ndarray:
    """Left-to-right product of poses, broadcasting over leading axes."""
    out = np.asarray(poses[0], dtype=np.float64)
    for pose in poses[1:]:
        out = out @ np.asarray(pose, dtype=np.float64)
    return out


def relative_motions(poses: np.ndarray) -> np.ndarray:
    """(N, 4, 4) absolute poses -> (N-1, 4, 4) relative motions inv(T_{k-1}) @ T_k."""
    poses = np.asarray(poses, dtype=np.float64)
    return invert(poses[:-1]) @ poses[1:]


def accumulate(relative: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """Chain (..., N, 4, 4) relative motions into (..., N+1, 4, 4) poses starting at ``start`` (identity)."""
    relative = np.asarray(relative, dtype=np.float64)
    lead = relative.shape[:-3]
    n = relative.shape[-3]
    out = np.empty(lead + (n + 1, 4, 4))
    out[..., 0, :, :] = np.eye(4) if start is None else start
    for k in range(n):
        out[..., k + 1, :, :] = out[..., k, :, :] @ relative[..., k, :, :]
    return out


def euler_to_matrix(euler: np.ndarray) -> np.ndarray:
    """(..., 3) Euler (phi, theta, psi) in rad -> (..., 3, 3) R = Rz(psi) Ry(theta) Rx(phi)."""
    euler = np.asarray(euler, dtype=np.float64)
    cx, cy, cz = np.cos(euler[..., 0]), np.cos(euler[..., 1]), np.cos(euler[..., 2])
    sx, sy, sz = np.sin(euler[..., 0]), np.sin(euler[..., 1]), np.sin(euler[..., 2])
    rot = np.empty(euler.shape[:-1] + (3, 3))
    rot[..., 0, 0] = cz * cy
    rot[..., 0, 1] = cz * sy * sx - sz * cx
    rot[..., 0, 2] = cz * sy * cx + sz * sx
    rot[..., 1, 0] = sz * cy
    rot[..., 1, 1] = sz * sy * sx + cz * cx
    rot[..., 1, 2] = sz * sy * cx - cz * sx
    rot[..., 2, 0] = -sy
    rot[..., 2, 1] = cy * sx
    rot[..., 2, 2] = cy * cx
    return rot


def matrix_to_euler(rotation: np.ndarray) -> np.ndarray:
    """(..., 3, 3) -> (..., 3) Euler (phi, theta, psi); theta in [-pi/2, pi/2] (inverse of euler_to_matrix)."""
    rot = np.asarray(rotation, dtype=np.float64)
    phi = np.arctan2(rot[..., 2, 1], rot[..., 2, 2])
    theta = np.arctan2(-rot[..., 2, 0], np.hypot(rot[..., 2, 1], rot[..., 2, 2]))
    psi = np.arctan2(rot[..., 1, 0], rot[..., 0, 0])
    return np.stack([phi, theta, psi], axis=-1)


def translation_euler_to_pose(translation: np.ndarray, euler: np.ndarray) -> np.ndarray:
    """The model's 6-DoF output (t, Euler) as a 4x4 pose."""
    return make_pose(euler_to_matrix(euler), translation)


def pose_to_translation_euler(pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A 4x4 pose as the model's regression target (t, Euler)."""
    pose = np.asarray(pose, dtype=np.float64)
    return pose[..., :3, 3].copy(), matrix_to_euler(pose[..., :3, :3])


def so3_geodesic(rot_a: np.ndarray, rot_b: np.ndarray) -> np.ndarray:
    """Angle (rad) of rot_a^T rot_b, via atan2 so that small angles keep full precision."""
    rel = np.swapaxes(np.asarray(rot_a, dtype=np.float64), -1, -2) @ np.asarray(rot_b, dtype=np.float64)
    skew = np.stack(
        [rel[..., 2, 1] - rel[..., 1, 2], rel[..., 0, 2] - rel[..., 2, 0], rel[..., 1, 0] - rel[..., 0, 1]], axis=-1
    )
    sin = 0.5 * np.linalg.norm(skew, axis=-1)
    cos = 0.5 * (np.trace(rel, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(sin, cos)


def is_rotation(rotation: np.ndarray, atol: float = 1e-4) -> np.ndarray:
    """True where R^T R = I and det R = +1 within ``atol`` (real estimates are only orthonormal to ~1e-7)."""
    rot = np.asarray(rotation, dtype=np.float64)
    eye = np.eye(3)
    ortho = np.abs(np.swapaxes(rot, -1, -2) @ rot - eye).max(axis=(-2, -1)) <= atol
    return ortho & (np.abs(np.linalg.det(rot) - 1.0) <= atol)
