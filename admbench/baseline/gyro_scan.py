"""A classical reference built from the model's two priors alone: the gyro's rotation and the scans' translation.

Each step's rotation is its 16 gyro samples integrated (`admbench.windows.gyro_prior`), its translation the one
that aligning its two LiDAR scans gives (`admbench.windows.scan_alignment`), both in the store's calibration;
the steps are chained from the ground truth's frame 0 (the only thing it is given). A step without valid IMU data
takes the alignment's own rotation; a step whose scans do not align (or are invalid) repeats the last translation.
With `model.imu_prior: gyro` and `model.lidar_prior: scan` this is what the learned model starts from (its heads'
corrections start near zero), so a learned row is worth what it adds to this one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from admbench.errors import AdmbenchError
from admbench.geometry.se3 import accumulate
from admbench.windows.gyro_prior import gyro_rotations, imu_orientation_in_pose_frame
from admbench.windows.motion_frame import from_body, pose_frame_rotation
from admbench.windows.scan_alignment import Projection, lidar_pose_in_pose_frame, scan_motion

#: The reference's name in tables and the benchmark.
LABEL = "gyro + scan alignment (no learning)"


@dataclass
class GyroScanResult:
    poses: np.ndarray          #: (N, 4, 4) T_world_body (the store's pose frame)
    steps_without_scan: int    #: steps whose scans did not align (last translation repeated)
    steps_without_gyro: int    #: steps without valid IMU data (the alignment's rotation used)


def gyro_scan_from_arrays(view, store_attrs, lidar: np.ndarray, lidar_valid: np.ndarray, imu: np.ndarray,
                          imu_valid: np.ndarray) -> GyroScanResult:
    """The reference on given (e.g. degraded) LiDAR images (N, 6, H, W) and IMU windows (N, 16, 6) of a store
    sequence (``view``), with its calibration, times and frame-0 pose."""
    dataset = store_attrs.get("dataset")
    attrs = dict(view.attrs)
    mount = lidar_pose_in_pose_frame(dataset, attrs)
    if mount is None:
        raise AdmbenchError(f"sequence {view.name!r}: the KITTI store has no T_cam0_velo (calib.txt's Tr): where "
                            "the LiDAR is in the cam0 pose frame is unknown")
    c = pose_frame_rotation(dataset)
    axes = np.eye(4)
    axes[:3, :3] = c
    lidar_in_body = np.linalg.inv(axes) @ mount
    imu_in_body = c.T @ imu_orientation_in_pose_frame(dataset, attrs)
    gt = view.read("pose")
    n = len(gt)
    imu_ok = np.asarray(imu_valid, dtype=bool)[1:]
    scan_ok = np.asarray(lidar_valid, dtype=bool)
    rotations = gyro_rotations(np.asarray(imu, dtype=np.float32)[1:], view.read("time"), imu_ok, imu_in_body)
    projection = Projection.of_store(store_attrs, lidar.shape)
    steps = np.repeat(np.eye(4)[None], n - 1, axis=0)
    last_translation, no_scan = np.zeros(3), 0
    for k in range(1, n):
        motion = None
        if scan_ok[k - 1] and scan_ok[k]:
            motion = scan_motion(np.asarray(lidar[k - 1], np.float32), np.asarray(lidar[k], np.float32),
                                 projection, lidar_in_body)
        if motion is None:
            no_scan += 1
        else:
            last_translation = motion[:3, 3]
        steps[k - 1, :3, 3] = last_translation
        if imu_ok[k - 1]:
            steps[k - 1, :3, :3] = _orthonormal(rotations[k - 1])
        elif motion is not None:
            steps[k - 1, :3, :3] = motion[:3, :3]
    poses = accumulate(from_body(steps, c), gt[0])
    return GyroScanResult(poses, no_scan, int((~imu_ok).sum()))


def gyro_scan_sequence(view, store_attrs) -> GyroScanResult:
    """The reference on one store sequence as stored."""
    for name in ("lidar", "imu"):
        if name not in view:
            raise AdmbenchError(f"sequence {view.name!r} has no {name} array")
    n = len(view)
    lidar_valid = view.read("lidar_valid").astype(bool) if "lidar_valid" in view else np.ones(n, bool)
    if "frame_valid" in view:
        lidar_valid &= view.read("frame_valid").astype(bool)
    imu_valid = view.read("imu_valid").astype(bool) if "imu_valid" in view else np.ones(n, bool)
    return gyro_scan_from_arrays(view, store_attrs, view.read("lidar"), lidar_valid, view.read("imu"), imu_valid)


def _orthonormal(rotation: np.ndarray) -> np.ndarray:
    """A float32 rotation as the nearest float64 rotation (chained over hundreds of steps, float32's non-orthonormal
    part would otherwise grow)."""
    u, _, vt = np.linalg.svd(np.asarray(rotation, dtype=np.float64))
    return u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
