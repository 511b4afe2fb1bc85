"""One CARLA-Loc sequence (town × weather × dynamics) as the store writer sees it: frames are LiDAR sweeps.

Built from the town's converted common data (`common_data`), the files found on disk (`discovery`) and the
streams paired to the sweeps (`streams`); ground truth rebased so the first frame is the identity, IMU cut
into the shared 16-sample windows. Frames are read lazily, one at a time.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import cv2

from admbench.errors import InputError
from admbench.preprocess.readers.base import RawFrame
from admbench.preprocess.readers.carla_loc.common_data import TownData
from admbench.preprocess.readers.carla_loc.conventions import rebase
from admbench.preprocess.readers.carla_loc.discovery import sequence_files
from admbench.preprocess.readers.carla_loc.frame_files import lidar_points, radar_detections, typical_image_size
from admbench.preprocess.readers.carla_loc.keys import CarlaLocKeys
from admbench.preprocess.readers.carla_loc.streams import files_with_timestamps, match_to_lidar
from admbench.preprocess.readers.image_header import check_image_size
from admbench.preprocess.transforms.imu import N_SAMPLES, imu_windows


class CarlaLocSequence:
    """One town × weather × dynamics sequence; frames = LiDAR sweeps matched to the other streams."""

    def __init__(self, root: Path, town: TownData, weather: str, dynamics: str, sensors: Sequence[str],
                 keys: CarlaLocKeys, split: str, count_mismatch: str, input_handedness: str,
                 extrinsics: dict[str, Any], warnings: list[str], camera_size: tuple[int, int] | None = None):
        self.name = f"{town.town}/{weather}/{dynamics}"
        self.sensors = tuple(sensors)
        self.root, self.town, self.weather, self.dynamics = root, town, weather, dynamics
        self.split, self.input_handedness, self.extrinsics = split, input_handedness, extrinsics
        found = sequence_files(root, town.town, weather, dynamics, sensors, keys)
        self.lidar_dir, self.lidar_source = found.lidar_dir, found.lidar_source
        self.files, times = files_with_timestamps(self.name, found.files, town, keys, count_mismatch,
                                                  self.lidar_dir, root / town.town / weather / dynamics, warnings)
        matched = match_to_lidar(self.name, times, town, sensors, self.lidar_dir, warnings)
        self.dropped, self.lidar_index, self.times, self.match = (matched.dropped, matched.lidar_index,
                                                                  matched.times, matched.match)
        poses = town.gt_poses[self.match["gt"]]
        self.poses = rebase(poses)
        self.origin = poses[0]
        self.imu_windows, self.imu_valid, _ = imu_windows(town.imu_time, town.imu, self.times, N_SAMPLES)
        self.camera_size, self.camera_size_source = camera_size, "of the camera in sensor_config.yaml"
        if "rgb" in self.sensors and camera_size is None:
            self.camera_size = typical_image_size(self.files["rgb"])
            self.camera_size_source = "most of this sequence's images have"

    def __len__(self) -> int:
        return len(self.times)

    def attrs(self) -> dict[str, Any]:
        return {
            "frame_count": len(self), "town": self.town.town, "weather": self.weather, "dynamics": self.dynamics,
            "conditions": {"town": self.town.town, "weather": self.weather, "dynamics": self.dynamics},
            "split": self.split,
            "rates_hz": {k: round(v, 6) for k, v in self.town.rates.items()},
            "lidar_source": self.lidar_source, "dropped_unmatched_sweeps": self.dropped,
            "pose_frame": "right-handed (x fwd, y left, z up) vehicle = IMU pose, rebased: frame 0 = identity",
            "T_ueworld_rh_frame0": self.origin.tolist(),
            "imu_warmup_dropped": True, "handedness": self.town.handedness,
            "extrinsics": self.extrinsics,
            "sources": {s: str(fl[0].parent.relative_to(self.root)) for s, fl in self.files.items() if fl},
        }

    def frame(self, k: int) -> RawFrame:
        li = int(self.lidar_index[k])
        t = float(self.times[k])
        f = RawFrame(index=k, time=t, pose=self.poses[k].copy())
        if "lidar" in self.sensors:
            f.points = lidar_points(self.files["lidar"][li], self.input_handedness, k)
        if "rgb" in self.sensors:
            p = self.files["rgb"][int(self.match["rgb"][k])]
            check_image_size(p, k, self.camera_size, self.camera_size_source)
            img = cv2.imread(str(p), cv2.IMREAD_COLOR)
            if img is None:
                raise InputError("cannot read image", path=p, frame=k)
            f.rgb = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
        if "radar" in self.sensors:
            f.radar = radar_detections(self.files["radar"][int(self.match["radar"][k])], self.input_handedness, k)
        if "imu" in self.sensors:
            f.imu, f.imu_valid = self.imu_windows[k].copy(), bool(self.imu_valid[k])
        return f
