"""The contract between raw-format readers and the shared store writer.

A reader (one module or package per raw format, e.g. `kitti.py`, `carla_loc/`) turns a raw dataset into
`SequenceSource` objects. Each source yields `RawFrame`s that are already in admbench's conventions
(DESIGN §2: right-handed frames, metres, seconds, radians; LiDAR points in the LiDAR frame, IMU in
the IMU frame, pose = ground-truth ``T_world_body``). The shared transforms (spherical projection,
normals, radar BEV, image resize) and the store writer are then the same code for every dataset,
so a new dataset is one new reader file with a typed `open_<format>(...) -> DatasetSpec` (`kitti.open_kitti`,
`carla_loc.open_carla_loc`, `rosbag.open_rosbag`), which callers import and call directly.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np


@dataclass
class RawFrame:
    """One frame k of a sequence, in admbench conventions, before the shared transforms.

    Fields for sensors that were not requested, or that the dataset lacks, stay ``None``.
    """

    index: int
    time: float  #: seconds (the LiDAR sweep time)
    pose: np.ndarray  #: (4, 4) float64 ground truth T_world_body
    points: np.ndarray | None = None  #: (N, 3|4) float32 LiDAR points (x, y, z[, intensity]), LiDAR frame
    rgb: np.ndarray | None = None  #: (H, W, 3) uint8 left colour image, RGB order
    imu: np.ndarray | None = None  #: (16, 6) float32 [wx, wy, wz, ax, ay, az] over [t_{k-1}, t_k], IMU frame
    imu_valid: bool = False  #: False where the raw IMU does not cover the window
    radar: np.ndarray | None = None  #: (M, 4) float32 detections (velocity, azimuth, altitude, depth), right-handed
    invalid_reason: str | None = None  #: set when the user asked to continue past a bad frame
    point_times: np.ndarray | None = None  #: (N,) float64 per-point capture times where the raw data has them


class SequenceSource(Protocol):
    """One sequence of a raw dataset (one Zarr group)."""

    name: str  #: group name, e.g. "05" or "Town05/FoggyNoon/dynamic"
    sensors: Sequence[str]  #: the streams this source delivers, a subset of `admbench.sensor_sets.SENSORS`

    def __len__(self) -> int: ...

    def attrs(self) -> dict[str, Any]:
        """Per-sequence attributes: frame count, rates, calibration/extrinsics, conditions, split."""

    def frame(self, k: int) -> RawFrame:
        """Read frame k; raises `admbench.errors.InputError` naming file and frame on bad data."""


@dataclass
class DatasetSpec:
    """What a reader found under a raw root: its sequences and dataset-level attributes."""

    dataset: str
    sources: list[SequenceSource]
    attrs: dict[str, Any] = field(default_factory=dict)  #: provenance, source paths relative to the raw root
    warnings: list[str] = field(default_factory=list)  #: reported in the summary (e.g. sync-OXTS fallback)
    #: Every path the reader reads (roots, bags, side files): `--overwrite` never deletes a folder holding one.
    inputs: list[Path] = field(default_factory=list)
    #: Transform parameters the reader measured or read for this dataset (e.g. the CARLA LiDAR's range-image
    #: geometry): `run_preprocess` applies them under the caller's own parameters, so every caller gets them.
    suggested_params: dict[str, dict[str, Any]] = field(default_factory=dict)

    def __iter__(self) -> Iterator[SequenceSource]:
        return iter(self.sources)
