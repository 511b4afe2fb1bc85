"""One bag as the store writer sees it: frames on the LiDAR clock, the other streams matched to each sweep.

The LiDAR and camera topics are indexed once (log time and header stamp of every message) and their messages
read lazily, frame by frame, by log time; IMU and ground truth are read whole. Camera and ground truth take
the message nearest each sweep's stamp within half a LiDAR period (`admbench.time_match`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from admbench.errors import ConfigError, InputError
from admbench.preprocess.readers.base import RawFrame
from admbench.preprocess.readers.rosbag.bag_file import open_bag, read_messages, topic_connections
from admbench.preprocess.readers.rosbag.messages import (
    GT_TYPES,
    IMAGE,
    IMU,
    POINTCLOUD,
    gt_pose,
    image_to_rgb,
    imu_sample,
    pointcloud_to_points,
    stamp_ns,
)
from admbench.preprocess.transforms.imu import imu_windows
from admbench.time_match import match_nearest


class BagSequence:
    """One bag: frames on the LiDAR clock; other streams matched by header stamp."""

    def __init__(self, path: Path, name: str, sensors: Sequence[str], lidar_topic: str, imu_topic: str | None,
                 camera_topic: str | None, gt_path: Path | None, gt_topic: str | None,
                 extrinsics: dict[str, list], imu_max_gap: float):
        self.path, self.name, self.sensors = path, name, tuple(sensors)
        self.topics = {"lidar": lidar_topic, "imu": imu_topic, "rgb": camera_topic, "gt": gt_topic}
        self.extrinsics = extrinsics
        self._reader = None
        reader = self._get_reader()
        self.lidar_log, stamps = self._index(reader, lidar_topic, (POINTCLOUD,))
        if len(stamps) < 2:
            raise InputError(f"topic {lidar_topic} has {len(stamps)} message(s); a sequence needs at least 2",
                             path=path)
        bad = np.flatnonzero(np.diff(stamps) <= 0)
        if bad.size:
            k = int(bad[0]) + 1
            raise InputError(f"{lidar_topic} header stamps not increasing: {stamps[k]} ns after {stamps[k - 1]} ns",
                             path=path, frame=k)
        self.origin_ns = int(stamps[0])
        self.times = (stamps - self.origin_ns) / 1e9
        period = float(np.median(np.diff(self.times)))
        self.poses = self._ground_truth(reader, gt_path, gt_topic, stamps, period)
        self.camera_log = None
        if "rgb" in self.sensors:
            if camera_topic is None:
                raise ConfigError("rgb requested but no camera topic given (--camera-topic)")
            cam_log, cam_stamps = self._index(reader, camera_topic, (IMAGE,))
            idx = match_nearest(stamps, cam_stamps, 0.5 * period * 1e9)
            if (idx < 0).any():
                k = int(np.argmax(idx < 0))
                raise InputError(f"no {camera_topic} image within {0.5 * period:.3f} s of the sweep", path=path,
                                 frame=k)
            self.camera_log = cam_log[idx]
        self.imu = None
        if "imu" in self.sensors:
            if imu_topic is None:
                raise ConfigError("imu requested but no IMU topic given (--imu-topic)")
            conns = topic_connections(reader, path, imu_topic, (IMU,))
            t, x = [], []
            for _, _, m in read_messages(reader, self.path, conns, f"the {imu_topic} messages"):
                t.append(stamp_ns(m))
                x.append(imu_sample(m))
            t = np.asarray(t, dtype=np.int64)
            bad = np.flatnonzero(np.diff(t) <= 0)
            if bad.size:
                raise InputError(f"{imu_topic} header stamps not increasing at message {int(bad[0]) + 1}", path=path)
            self.imu = imu_windows((t - self.origin_ns) / 1e9, np.asarray(x, dtype=np.float64), self.times,
                                   max_gap_periods=imu_max_gap)

    def _get_reader(self):
        if self._reader is None:
            self._reader = open_bag(self.path)
        return self._reader

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_reader"] = None  # an open bag stays in its process; workers reopen it
        return state

    def _index(self, reader, topic: str, types: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """(log times, header stamps) of every message on ``topic``, both int64 ns."""
        conns = topic_connections(reader, self.path, topic, types)
        log, stamps = [], []
        for _, t, m in read_messages(reader, self.path, conns, f"the {topic} messages"):
            log.append(t)
            stamps.append(stamp_ns(m))
        return np.asarray(log, dtype=np.int64), np.asarray(stamps, dtype=np.int64)

    def _ground_truth(self, reader, gt_path, gt_topic, stamps: np.ndarray, period: float) -> np.ndarray:
        if (gt_path is None) == (gt_topic is None):
            raise ConfigError("give the ground truth as exactly one of --gt FILE or --gt-topic TOPIC")
        if gt_topic is not None:
            conns = topic_connections(reader, self.path, gt_topic, GT_TYPES)
            gt_t, gt_p = [], []
            for conn, _, m in read_messages(reader, self.path, conns, f"the {gt_topic} messages"):
                gt_t.append(stamp_ns(m))
                gt_p.append(gt_pose(m, conn.msgtype))
            gt_t, where = np.asarray(gt_t, dtype=np.int64), f"{gt_topic} in {self.path}"
        else:
            from admbench.eval.trajectory_io import read_trajectory

            traj = read_trajectory(gt_path)
            if traj.timestamps is None:
                if len(traj.poses) != len(stamps):
                    raise InputError(f"{len(traj.poses)} poses (KITTI format, no stamps) but the bag has "
                                     f"{len(stamps)} LiDAR frames", path=gt_path)
                return np.asarray(traj.poses, dtype=np.float64)
            gt_t = np.round(np.asarray(traj.timestamps, dtype=np.float64) * 1e9).astype(np.int64)
            gt_p, where = list(traj.poses), str(gt_path)
        idx = match_nearest(stamps, gt_t, 0.5 * period * 1e9)
        if (idx < 0).any():
            k = int(np.argmax(idx < 0))
            raise InputError(f"no ground-truth pose within {0.5 * period:.3f} s of the sweep at "
                             f"{stamps[k] / 1e9:.6f} s (ground truth from {where})", path=self.path, frame=k)
        return np.stack([gt_p[i] for i in idx]).astype(np.float64)

    def __len__(self) -> int:
        return len(self.times)

    def attrs(self) -> dict[str, Any]:
        return {"frame_count": len(self), "rate_hz": round(1.0 / float(np.median(np.diff(self.times))), 6),
                "bag": self.path.name, "topics": {k: v for k, v in self.topics.items() if v},
                "time_origin_ns": self.origin_ns, "extrinsics": self.extrinsics,
                **({"T_body_lidar": self.extrinsics["T_body_lidar"]} if "T_body_lidar" in self.extrinsics else {}),
                "imu_invalid_reasons": ({str(k): r for k, r in enumerate(self.imu[2]) if r is not None}
                                        if self.imu is not None else {})}

    def _message(self, topic: str, log_ns: int, frame: int) -> Any:
        reader = self._get_reader()
        conns = [c for c in reader.connections if c.topic == topic]
        for _, _, msg in read_messages(reader, self.path, conns, f"the {topic} message", frame,
                                       start=int(log_ns), stop=int(log_ns) + 1):
            return msg
        raise InputError(f"message of {topic} at log time {log_ns} ns vanished", path=self.path, frame=frame)

    def frame(self, k: int) -> RawFrame:
        frame = RawFrame(index=k, time=float(self.times[k]), pose=self.poses[k].copy())
        if "lidar" in self.sensors:
            pts, times = pointcloud_to_points(self._message(self.topics["lidar"], self.lidar_log[k], k), self.path, k)
            if len(pts) == 0:
                raise InputError("empty point cloud (0 points)", path=self.path, frame=k)
            frame.points, frame.point_times = pts, times
        if "rgb" in self.sensors:
            frame.rgb = image_to_rgb(self._message(self.topics["rgb"], self.camera_log[k], k), self.path, k)
        if self.imu is not None:
            frame.imu, frame.imu_valid = self.imu[0][k].copy(), bool(self.imu[1][k])
        return frame
