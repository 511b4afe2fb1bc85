"""The CARLA-Loc reader, `open_carla_loc`: finds the sequences, validates every town, describes the dataset.

One sequence (store group ``Town/Weather/dynamics``) per town × weather × dynamics found on disk; the
paper's split (train: every town but Town05, test: Town05) is recorded per group and in the dataset
attributes, and checked for leakage.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from admbench.config.preprocess import DYNAMICS, WEATHERS
from admbench.errors import AdmbenchError, ConfigError, InputError
from admbench.preprocess.readers.base import DatasetSpec
from admbench.preprocess.readers.carla_loc.common_data import load_town
from admbench.preprocess.readers.carla_loc.discovery import find_towns, has_sequence, no_sequence_error
from admbench.preprocess.readers.carla_loc.geometry import lidar_geometry, lidar_projection_params
from admbench.preprocess.readers.carla_loc.keys import CarlaLocKeys
from admbench.preprocess.readers.carla_loc.options import READER, TEST_TOWNS
from admbench.preprocess.readers.carla_loc.sensor_config import camera_size, read_sensor_config, sensor_extrinsics
from admbench.preprocess.readers.carla_loc.sequence import CarlaLocSequence
from admbench.preprocess.readers.carla_loc.splits import check_split_leakage, split_of
from admbench.sensor_sets import SENSORS


def open_carla_loc(root: str | Path, *, towns: Sequence[str] | None = None, weathers: Sequence[str] | None = None,
                   dynamics: Sequence[str] | None = None, sensors: Sequence[str] = READER.sensors,
                   keys: CarlaLocKeys | dict[str, str] | None = None, test_towns: Sequence[str] = TEST_TOWNS,
                   input_handedness: str = READER.input_handedness, flip_gyro: bool = False,
                   handedness_check: str = READER.handedness_check, imu_warmup: int = READER.imu_warmup,
                   count_mismatch: str = READER.count_mismatch, lidar_channels: int | None = None,
                   lidar_fov_up: float | None = None, lidar_fov_down: float | None = None,
                   lidar_width: int | None = None, **_ignored: Any) -> DatasetSpec:
    """Find the CARLA-Loc sequences under ``root`` and validate every town's common data."""
    root = Path(root)
    if not root.is_dir():
        raise InputError("CARLA-Loc root folder does not exist", path=root)
    keys = keys if isinstance(keys, CarlaLocKeys) else CarlaLocKeys.from_mapping(dict(keys or {}))
    bad = sorted(set(sensors) - set(SENSORS))
    if bad:
        raise ConfigError(f"unknown sensor(s) {', '.join(bad)}; known: {', '.join(SENSORS)}")
    if count_mismatch not in ("error", "trim"):
        raise ConfigError(f"--count-mismatch must be error or trim, not {count_mismatch!r}")
    town_list = find_towns(root, towns)
    warnings: list[str] = []
    sources: list[CarlaLocSequence] = []
    layouts: dict[str, str] = {}
    configs: dict[str, Any] = {}
    for town in town_list:
        td = load_town(root, town, keys, sensors, imu_warmup=imu_warmup, input_handedness=input_handedness,
                       flip_gyro=flip_gyro, handedness_check=handedness_check, warnings=warnings)
        layouts[town] = td.layout
        cfg, cfg_path = read_sensor_config(root, town)
        configs[town] = cfg
        ext = sensor_extrinsics(cfg, cfg_path, warnings)
        found = 0
        for weather in weathers or WEATHERS:
            for dyn in dynamics or DYNAMICS:
                if not has_sequence(root, town, weather, dyn, weathers, dynamics):
                    continue
                sources.append(CarlaLocSequence(root, td, weather, dyn, sensors, keys, split_of(town, test_towns),
                                                count_mismatch, input_handedness, ext, warnings,
                                                camera_size=camera_size(cfg)))
                found += 1
        if not found:
            raise no_sequence_error(root, town)
    splits = {"train": [s.name for s in sources if s.split == "train"],
              "test": [s.name for s in sources if s.split == "test"]}
    leaks = check_split_leakage(splits)
    if leaks:
        raise AdmbenchError("split leakage: " + "; ".join(leaks))
    lidar = lidar_geometry(sources, configs, lidar_channels, lidar_fov_up, lidar_fov_down, lidar_width, warnings)
    params = {"towns": town_list, "weathers": list(weathers or WEATHERS), "dynamics": list(dynamics or DYNAMICS),
              "sensors": list(sensors), "keys": asdict(keys), "test_towns": list(test_towns),
              "input_handedness": input_handedness, "flip_gyro": flip_gyro, "handedness_check": handedness_check,
              "imu_warmup": imu_warmup, "count_mismatch": count_mismatch,
              "lidar_options": {"channels": lidar_channels, "fov_up": lidar_fov_up, "fov_down": lidar_fov_down,
                                "width": lidar_width}}
    attrs = {"params": params, "root": str(root),
             "licence": "CARLA-Loc: not stated in its public sources (check the dataset page); "
                        "synthetic data: admbench",
             "inputs": _input_digest(root, sources),
             "towns": town_list, "splits": splits, "lidar_projection": lidar_projection_params(lidar),
             "split_rule": f"test: {', '.join(test_towns)} (all its conditions); train: every other town",
             "keys": {k: v for k, v in asdict(keys).items()}, "common_data_layout": layouts,
             "input_handedness": input_handedness, "imu_warmup_dropped": imu_warmup,
             "lidar_geometry": lidar, "sensor_config": configs}
    return DatasetSpec(dataset="carla-loc", sources=list(sources), attrs=attrs, warnings=warnings, inputs=[root],
                       suggested_params={"lidar": attrs["lidar_projection"]} if "lidar" in sensors else {})


def _input_digest(root: Path, sources: list[CarlaLocSequence]) -> dict[str, Any]:
    """Count, bytes and a hash of the input names and sizes (provenance; cheap: no file is read)."""
    paths = sorted({p for s in sources for fl in s.files.values() for p in fl}
                   | {s.town.path for s in sources})
    digest = hashlib.sha256()
    total = 0
    for p in paths:
        size = p.stat().st_size
        total += size
        digest.update(f"{p.relative_to(root)}:{size};".encode())
    return {"files": len(paths), "bytes": total, "names_sizes_sha256": digest.hexdigest()}
