"""Differentiable torch twin of `admbench.geometry.se3` (same conventions, any float dtype)."""

from __future__ import annotations

import torch


def make_pose(rotation: torch.Tensor, translation: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) and (..., 3) -> (..., 4, 4), differentiable in both."""
    top = torch.cat([rotation, translation.unsqueeze(-1)], dim=-1)
    bottom = torch.zeros(top.shape[:-2] + (1, 4), dtype=top.dtype, device=top.device)
    bottom[..., 0, 3] = 1.0
    return torch.cat([top, bottom], dim=-2)


def invert(pose: torch.Tensor) -> torch.Tensor:
    """Rigid inverse [R^T | -R^T t]."""
    rot_t = pose[..., :3, :3].transpose(-1, -2)
    return make_pose(rot_t, -(rot_t @ pose[..., :3, 3:]).squeeze(-1))


def euler_to_matrix(euler: torch.Tensor) -> torch.Tensor:
    """(..., 3) Euler (phi, theta, psi) -> (..., 3, 3) R = Rz(psi) Ry(theta) Rx(phi)."""
    cx, cy, cz = torch.cos(euler[..., 0]), torch.cos(euler[..., 1]), torch.cos(euler[..., 2])
    sx, sy, sz = torch.sin(euler[..., 0]), torch.sin(euler[..., 1]), torch.sin(euler[..., 2])
    rows = [
        torch.stack([cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx], dim=-1),
        torch.stack([sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx], dim=-1),
        torch.stack([-sy, cy * sx, cy * cx], dim=-1),
    ]
    return torch.stack(rows, dim=-2)


def matrix_to_euler(rotation: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) -> (..., 3) Euler (phi, theta, psi)."""
    phi = torch.atan2(rotation[..., 2, 1], rotation[..., 2, 2])
    theta = torch.atan2(-rotation[..., 2, 0], torch.hypot(rotation[..., 2, 1], rotation[..., 2, 2]))
    psi = torch.atan2(rotation[..., 1, 0], rotation[..., 0, 0])
    return torch.stack([phi, theta, psi], dim=-1)


def translation_euler_to_pose(translation: torch.Tensor, euler: torch.Tensor) -> torch.Tensor:
    """The model's (t, Euler) output as differentiable 4x4 poses."""
    return make_pose(euler_to_matrix(euler), translation)


def relative_motions(poses: torch.Tensor) -> torch.Tensor:
    """(..., N, 4, 4) -> (..., N-1, 4, 4) inv(T_{k-1}) @ T_k."""
    return invert(poses[..., :-1, :, :]) @ poses[..., 1:, :, :]


def accumulate(relative: torch.Tensor, start: torch.Tensor | None = None) -> torch.Tensor:
    """Chain (..., N, 4, 4) relative motions into (..., N+1, 4, 4) poses, differentiably."""
    lead = relative.shape[:-3]
    if start is None:
        start = torch.eye(4, dtype=relative.dtype, device=relative.device).expand(lead + (4, 4))
    poses = [start]
    for k in range(relative.shape[-3]):
        poses.append(poses[-1] @ relative[..., k, :, :])
    return torch.stack(poses, dim=-3)


def so3_geodesic(rot_a: torch.Tensor, rot_b: torch.Tensor, eps: float = 1e-12) -> torch.Tensor:
    """Angle (rad) of rot_a^T rot_b via atan2; ``eps`` keeps the gradient finite at zero angle."""
    rel = rot_a.transpose(-1, -2) @ rot_b
    skew = torch.stack(
        [rel[..., 2, 1] - rel[..., 1, 2], rel[..., 0, 2] - rel[..., 2, 0], rel[..., 1, 0] - rel[..., 0, 1]], dim=-1
    )
    sin = 0.5 * torch.sqrt((skew * skew).sum(-1) + eps)
    cos = 0.5 * (rel.diagonal(dim1=-2, dim2=-1).sum(-1) - 1.0)
    return torch.atan2(sin, cos)
