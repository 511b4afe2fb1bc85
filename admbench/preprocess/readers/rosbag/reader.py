"""The ROS-bag reader, `open_rosbag`: one sequence per bag, options checked, the dataset described."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path

from admbench.config.preprocess import ImuParams, RosbagReader
from admbench.errors import ConfigError, InputError
from admbench.output_paths import check_name
from admbench.preprocess.readers.base import DatasetSpec
from admbench.preprocess.readers.rosbag.extrinsics import read_extrinsics
from admbench.preprocess.readers.rosbag.sequence import BagSequence

#: The `imu` parameters a caller leaves out.
IMU_DEFAULTS = ImuParams()


def open_rosbag(bags: Sequence[str | Path], *, lidar_topic: str = RosbagReader().lidar_topic,
                imu_topic: str | None = None, camera_topic: str | None = None, gt_path: str | Path | None = None,
                gt_topic: str | None = None, extrinsics: str | Path | None = None, sensors: Sequence[str] | None = None,
                names: Sequence[str] | None = None, imu_max_gap: float = IMU_DEFAULTS.max_gap) -> DatasetSpec:
    """Open ROS1 / ROS2 bags, one sequence each; ``sensors`` default: lidar plus what has a topic."""
    paths = [Path(b) for b in ([bags] if isinstance(bags, (str, Path)) else bags)]
    if not paths:
        raise ConfigError("give at least one bag")
    for p in paths:
        if not p.exists():
            raise InputError("bag not found", path=p)
    if sensors is None:
        sensors = ["lidar"] + (["rgb"] if camera_topic else []) + (["imu"] if imu_topic else [])
    unknown = set(sensors) - {"lidar", "rgb", "imu"}
    if unknown:
        raise ConfigError(f"a bag reader delivers lidar, rgb and imu, not {', '.join(sorted(unknown))}")
    given = bool(names)
    names = list(names) if names else [p.stem if p.is_file() else p.name for p in paths]
    for name in names:   # each becomes the store's group and every prediction's file name
        check_name(name, "--names: sequence" if given else "the bag's sequence (name it with --names)")
    if len(names) != len(paths) or len(set(names)) != len(names):
        raise ConfigError(f"sequence names {names} must be unique, one per bag")
    ext = read_extrinsics(Path(extrinsics) if extrinsics else None)
    warnings = [] if ext else ["no --extrinsics file: no sensor extrinsics stored (LiDAR frame taken as body frame)"]
    sources = [BagSequence(p, n, sensors, lidar_topic, imu_topic, camera_topic, Path(gt_path) if gt_path else None,
                           gt_topic, ext, imu_max_gap) for p, n in zip(paths, names)]
    digest = hashlib.sha256()
    for p in paths:
        for f in sorted([p] if p.is_file() else p.rglob("*")):
            if f.is_file():
                digest.update(f"{f.name}:{f.stat().st_size};".encode())
    params = {"lidar_topic": lidar_topic, "imu_topic": imu_topic, "camera_topic": camera_topic,
              "gt": str(gt_path) if gt_path else None, "gt_topic": gt_topic, "sensors": list(sensors),
              "imu_max_gap": imu_max_gap, "extrinsics": ext}
    attrs = {"params": params, "bags": [str(p) for p in paths],
             "inputs": {"names_sizes_sha256": digest.hexdigest()}}
    inputs = [*paths, *([Path(gt_path)] if gt_path else []), *([Path(extrinsics)] if extrinsics else [])]
    return DatasetSpec(dataset="rosbag", sources=sources, attrs=attrs, warnings=warnings, inputs=inputs)
