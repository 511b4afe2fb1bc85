"""Shared SE(3)/SO(3) geometry: one convention for every stage (DESIGN §2).

`admbench.geometry.se3` is the numpy (float64) reference; `admbench.geometry.torch_se3`
is the differentiable torch twin used by the model's losses. Both agree to 1e-9 / 1e-6.
"""

from admbench.geometry.se3 import (
    accumulate,
    compose,
    euler_to_matrix,
    invert,
    is_rotation,
    make_pose,
    matrix_to_euler,
    nearest_rigid,
    pose_to_translation_euler,
    relative_motions,
    so3_geodesic,
    translation_euler_to_pose,
)

__all__ = [
    "accumulate",
    "compose",
    "euler_to_matrix",
    "invert",
    "is_rotation",
    "make_pose",
    "matrix_to_euler",
    "nearest_rigid",
    "pose_to_translation_euler",
    "relative_motions",
    "so3_geodesic",
    "translation_euler_to_pose",
]
