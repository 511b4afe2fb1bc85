"""CARLA's left-handed frames -> admbench's right-handed ones (DESIGN §2), and the self-check.

CARLA / Unreal use x forward, y right, z up (left-handed). Mirroring y, M = diag(1, -1, 1), gives
x forward, y left, z up:

- points, locations, accelerations (vectors): (x, y, z) -> (x, -y, z);
- angular velocity (a pseudo-vector, -M·w): (wx, wy, wz) -> (-wx, wy, -wz);
- radar azimuth is measured toward +y, so it is negated; velocity, altitude and depth are unchanged;
- a carla.Rotation [pitch, yaw, roll] in degrees is the matrix R_L = Rz(yaw)·Ry(-pitch)·Rx(-roll) (CARLA's
  ``Transform::GetMatrix``); M·R_L·M = Rz(-yaw)·Ry(-pitch)·Rx(roll), i.e. admbench Euler
  (phi, theta, psi) = (roll, -pitch, -yaw) in radians: yaw and pitch negated.

The self-check compares the gyro's yaw rate with the yaw rate of the ground-truth poses: both are
mirrored together, so after a correct conversion they agree in sign whatever the handedness of the
raw data; a disagreement means one of the two streams was stored in another convention.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from admbench.geometry.se3 import MIRROR_Y, euler_to_matrix, invert, make_pose  # noqa: F401  (MIRROR_Y re-exported: the mirror these conventions use)


def vectors_to_right_handed(v: np.ndarray) -> np.ndarray:
    """Points / locations / accelerations (..., >=3): negate y, keep the other columns."""
    out = np.array(v, copy=True)
    out[..., 1] = -out[..., 1]
    return out


def gyro_to_right_handed(w: np.ndarray) -> np.ndarray:
    """Angular velocity (..., 3): (wx, wy, wz) -> (-wx, wy, -wz)."""
    out = np.array(w, dtype=np.float64, copy=True)
    out[..., 0] = -out[..., 0]
    out[..., 2] = -out[..., 2]
    return out


def radar_to_right_handed(det: np.ndarray) -> np.ndarray:
    """(M, 4) (velocity, azimuth, altitude, depth): negate the azimuth."""
    out = np.array(det, copy=True)
    out[:, 1] = -out[:, 1]
    return out


def carla_rotation_matrix(pitch_yaw_roll_deg: np.ndarray) -> np.ndarray:
    """(..., 3) carla.Rotation [pitch, yaw, roll] (deg) -> (..., 3, 3) matrix in CARLA's own frame."""
    p, y, r = np.radians(np.moveaxis(np.asarray(pitch_yaw_roll_deg, dtype=np.float64), -1, 0))
    return euler_to_matrix(np.stack([-r, -p, y], axis=-1))


def carla_poses_to_right_handed(location: np.ndarray, pitch_yaw_roll_deg: np.ndarray) -> np.ndarray:
    """UE world location (N, 3) m and carla.Rotation (N, 3) deg -> (N, 4, 4) right-handed T_world_body."""
    p, y, r = np.radians(np.moveaxis(np.asarray(pitch_yaw_roll_deg, dtype=np.float64), -1, 0))
    rot = euler_to_matrix(np.stack([r, -p, -y], axis=-1))
    return make_pose(rot, vectors_to_right_handed(np.asarray(location, dtype=np.float64)))


def poses_passthrough(location: np.ndarray, pitch_yaw_roll_deg: np.ndarray) -> np.ndarray:
    """Already right-handed data stored with the same field layout: (roll, pitch, yaw) as given."""
    p, y, r = np.radians(np.moveaxis(np.asarray(pitch_yaw_roll_deg, dtype=np.float64), -1, 0))
    return make_pose(euler_to_matrix(np.stack([r, p, y], axis=-1)), np.asarray(location, dtype=np.float64))


def rebase(poses: np.ndarray) -> np.ndarray:
    """Express poses relative to the first one, so frame 0 is the identity."""
    return invert(poses[0])[None] @ poses


@dataclass
class YawAgreement:
    """Outcome of the gyro-vs-ground-truth yaw-rate sign check."""

    correlation: float  #: normalised sum(gyro_z · gt_yaw_rate), in [-1, 1]
    max_gt_yaw_rate: float  #: rad/s; below `min_turn_rate` the check is inconclusive
    conclusive: bool

    @property
    def agrees(self) -> bool:
        return self.correlation > 0


def yaw_rate_agreement(imu_time: np.ndarray, gyro: np.ndarray, gt_time: np.ndarray, gt_poses: np.ndarray,
                       min_turn_rate: float = 0.05) -> YawAgreement:
    """Compare the gyro z rate with the body-frame yaw rate of the ground-truth poses on GT intervals."""
    rel = np.linalg.inv(gt_poses[:-1, :3, :3]) @ gt_poses[1:, :3, :3]
    dt = np.diff(gt_time)
    ok = dt > 0
    rate = Rotation.from_matrix(rel[ok]).as_rotvec()[:, 2] / dt[ok]
    mid = 0.5 * (gt_time[:-1] + gt_time[1:])[ok]
    inside = (mid >= imu_time[0]) & (mid <= imu_time[-1])
    gz = np.interp(mid[inside], imu_time, gyro[:, 2])
    rate = rate[inside]
    denom = float(np.linalg.norm(gz) * np.linalg.norm(rate))
    corr = float(gz @ rate / denom) if denom > 0 else 0.0
    peak = float(np.max(np.abs(rate))) if rate.size else 0.0
    return YawAgreement(correlation=corr, max_gt_yaw_rate=peak, conclusive=peak >= min_turn_rate)
