"""Left-right mirror augmentation: a training window as if the world were reflected in the car's x-z plane.

Odometry data is lopsided (a short drive may turn mostly one way; a held-out one, the other), and a
learned model fits the turns it saw. Reflecting the world in the vehicle's vertical x-z plane gives
another physically consistent drive with every turn reversed, so it doubles the variety of motions
at no recording cost. With M = diag(1, -1, 1) in the x-forward / y-left / z-up axes every sensor
stream uses (DESIGN §2; the same mirror as CARLA's left-handed -> right-handed conversion):

- LiDAR vertex/normal images: column c -> W-1-c (azimuth -> -azimuth in the spherical projection)
  and the y channels negated; exact.
- Radar BEV: columns span y symmetrically about 0, so column j -> W-1-j; density, height and Doppler
  are unchanged (radial speed is invariant under reflection); exact for a symmetric grid.
- Camera: the image flipped horizontally. Exact for a camera on the mirror plane with a centred principal
  point; KITTI's image_2 sits 6 cm to the left of cam0 with its principal point 13 px off centre, so it is
  an approximation there (a little parallax), one that flip augmentation in visual odometry accepts.
- IMU [wx, wy, wz, ax, ay, az]: angular rate is a pseudo-vector, -M w = (-wx, wy, -wz); specific force
  is a vector, M a = (ax, -ay, az). The lever arm of an IMU off the plane is ignored (|w|^2 r, < 0.02
  m/s^2 for KITTI's 0.32 m at the demo's turn rates: below the accelerometer noise).
- Targets: a relative motion T in the body axes becomes M T M; in a dataset's own pose axes (motion
  frame ``native``) the mirror there is C M C^T, with C from `motion_frame`.
"""

from __future__ import annotations

import numpy as np

from admbench.geometry.se3 import MIRROR_Y

IMU_SIGNS = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0], dtype=np.float32)  #: [w; a] under the mirror
LIDAR_Y_CHANNELS = (1, 4)  #: normal y, vertex y in the (6, H, W) [normals; vertices] image


def mirror_sensor(sensor: str, raw: np.ndarray) -> np.ndarray:
    """One sensor's raw (un-normalised) window, mirrored: frames (T+1, C, H, W) or IMU (T, 16, 6)."""
    if sensor == "imu":
        return (raw * IMU_SIGNS).astype(raw.dtype)
    out = np.ascontiguousarray(raw[..., ::-1])
    if sensor == "lidar":
        for c in LIDAR_Y_CHANNELS:
            np.negative(out[:, c], out=out[:, c])
        out[out == 0] = 0.0  # -0.0 -> 0.0: an empty pixel stays all zero, bit for bit
    return out


def mirror_motions(rel: np.ndarray, pose_axes: np.ndarray) -> np.ndarray:
    """Relative motions (..., 4, 4) mirrored; ``pose_axes`` (3, 3) maps body axes to the motions' axes
    (identity when the motions are already in the body axes)."""
    m = np.eye(4)
    m[:3, :3] = pose_axes @ MIRROR_Y @ pose_axes.T
    return (m @ rel @ m).astype(rel.dtype)


def symmetric_radar_grid(attrs: dict) -> bool:
    """Whether a store's radar BEV columns span y symmetrically about 0 (needed to mirror it exactly)."""
    p = (attrs.get("params") or {}).get("radar") or {}
    y_min, y_max = p.get("y_min"), p.get("y_max")
    return y_min is not None and y_max is not None and abs(float(y_min) + float(y_max)) < 1e-9
