"""Build small KITTI odometry + raw trees in tmp from the real fixture (symlinked scans)."""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

DATE, DRIVE = "2011_10_03", "0027"
YAW_RATE = 0.3  # rad/s about the camera's -y (vehicle up) axis


def odometry_tree(fixtures: Path, tmp: Path, images: bool = False, turning: bool = False) -> Path:
    """tmp/odometry/dataset with sequence 00 (6 real scans); returns the dataset root."""
    src = fixtures / "kitti_odom_seq00_velodyne"
    root = tmp / "odometry" / "dataset"
    seq = root / "sequences" / "00"
    (seq / "velodyne").mkdir(parents=True)
    for f in sorted((src / "sequences" / "00" / "velodyne").glob("*.bin")):
        (seq / "velodyne" / f.name).symlink_to(f)
    shutil.copy(src / "sequences" / "00" / "calib.txt", seq / "calib.txt")
    shutil.copy(src / "sequences" / "00" / "times.txt", seq / "times.txt")
    (root / "poses").mkdir()
    if turning:
        times = np.loadtxt(seq / "times.txt")
        lines = []
        for t in times:
            rot = Rotation.from_rotvec([0.0, -YAW_RATE * t, 0.0]).as_matrix()
            pose = np.hstack([rot, [[0.0], [0.0], [8.0 * t]]])
            lines.append(" ".join(f"{v:.9e}" for v in pose.reshape(-1)))
        (root / "poses" / "00.txt").write_text("\n".join(lines) + "\n")
    else:
        shutil.copy(src / "poses" / "00.txt", root / "poses" / "00.txt")
    if images:
        (seq / "image_2").mkdir()
        rng = np.random.default_rng(0)
        for k in range(6):
            cv2.imwrite(str(seq / "image_2" / f"{k:06d}.png"), rng.integers(0, 255, (376, 1241, 3), dtype=np.uint8))
    return root


def _stamp(t: float) -> str:
    ns = int(round(t * 1e9))
    return f"{DATE.replace('_', '-')} 13:00:{ns // 10**9:02d}.{ns % 10**9:09d}"


def raw_tree(fixtures: Path, tmp: Path, odometry_root: Path, start: int = 0, gap: tuple[float, float] | None = None
             ) -> Path:
    """tmp/raw with the sync velodyne timestamps and a 100 Hz extract OXTS whose gyro matches the poses."""
    import pykitti.utils

    calib_src = fixtures / "kitti_raw_2011_09_26_drive_0001" / "2011_09_26"
    raw = tmp / "raw"
    date = raw / DATE
    date.mkdir(parents=True)
    for name in ("calib_imu_to_velo.txt", "calib_cam_to_cam.txt", "calib_velo_to_cam.txt"):
        shutil.copy(calib_src / name, date / name)
    times = np.loadtxt(odometry_root / "sequences" / "00" / "times.txt") + 1.0 + 0.123456789
    n = len(times)
    velo = date / f"{DATE}_drive_{DRIVE}_sync" / "velodyne_points"
    velo.mkdir(parents=True)
    sync_times = np.concatenate([times[0] - 0.1 * np.arange(start, 0, -1), times])
    (velo / "timestamps.txt").write_text("\n".join(_stamp(t) for t in sync_times) + "\n")
    # Gyro in the IMU frame: the camera-frame rotation rate mapped through T_cam0_imu.
    calib = pykitti.utils.read_calib_file(str(odometry_root / "sequences" / "00" / "calib.txt"))
    tr = np.vstack([np.reshape(calib["Tr"], (3, 4)), [0, 0, 0, 1]])
    imu_velo = pykitti.utils.read_calib_file(str(date / "calib_imu_to_velo.txt"))
    r_cam_imu = tr[:3, :3] @ np.reshape(imu_velo["R"], (3, 3))
    poses = np.loadtxt(odometry_root / "poses" / "00.txt").reshape(-1, 3, 4)
    oxts = date / f"{DATE}_drive_{DRIVE}_extract" / "oxts"
    (oxts / "data").mkdir(parents=True)
    t_imu = np.arange(sync_times[0] - 0.2, sync_times[-1] + 0.2, 0.01)
    if gap is not None:
        t_imu = t_imu[(t_imu < gap[0]) | (t_imu > gap[1])]
    rel = [Rotation.from_matrix(poses[k - 1][:, :3].T @ poses[k][:, :3]).as_rotvec() / (times[k] - times[k - 1])
           for k in range(1, n)]
    stamps = []
    for i, t in enumerate(t_imu):
        k = int(np.clip(np.searchsorted(times, t), 1, n - 1))
        w_imu = r_cam_imu.T @ rel[k - 1]
        fields = [49.0, 8.4, 116.0, 0.0, 0.0, 0.0] + [0.0] * 5 + [0.1, 0.2, 9.81] + [0.0] * 3 + list(w_imu) + \
            [0.0] * 3 + [0.1, 0.1, 4, 11, 6, 6, 6]
        (oxts / "data" / f"{i:010d}.txt").write_text(" ".join(repr(float(v)) if j < 25 else str(int(v))
                                                           for j, v in enumerate(fields)) + "\n")
        stamps.append(_stamp(t))
    (oxts / "timestamps.txt").write_text("\n".join(stamps) + "\n")
    (odometry_root.parent / "mapping.txt").write_text(
        "Nr.     Sequence name     Start   End\n" f"00: {DATE}_drive_{DRIVE} {start:06d} {start + n - 1:06d}\n")
    return raw
