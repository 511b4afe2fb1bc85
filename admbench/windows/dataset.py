"""Training windows over admbench stores.

A window is T steps (T+1 frames) starting every ``stride`` frames of a sequence; windows are cut
at load time from the per-frame arrays, never stored twice. Inputs are normalised with the
store's per-channel statistics; targets are the T ground-truth relative motions
``inv(T_{k-1}) @ T_k``. Augmentation / degradation is seeded per (seed, epoch, window) and
recorded in the run config, so a run is reproducible and its robustness setting is explicit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.utils.data import Dataset, DistributedSampler, Sampler

from admbench.config.data import Augment, DataConfig
from admbench.config.train import TrainConfig
from admbench.errors import AdmbenchError, ConfigError
from admbench.geometry.se3 import MIRROR_Y, make_pose, relative_motions
from admbench.store import open_store
from admbench.store.schema import FRAME_STREAMS, SENSOR_ARRAYS, VALID_ARRAY  # noqa: F401 - re-exported
from admbench.windows.finite_inputs import require_finite
from admbench.windows.gyro_prior import gyro_rotations, imu_orientation_in_pose_frame
from admbench.windows.mirror import mirror_motions, mirror_sensor, symmetric_radar_grid
from admbench.windows.motion_frame import pose_frame_rotation, to_body
from admbench.windows.scan_alignment import Projection, ScanPriors, lidar_pose_in_pose_frame

#: The sections' defaults, for datasets made without a config (tests, tools).
TRAIN, DATA = TrainConfig(), DataConfig()


@dataclass(frozen=True)
class HeldInSplit:
    """Held-in validation: the last ``fraction`` of each sequence's frames (at least one window's T+1) is the
    validation part, the frames before it the training part; no window crosses the split. ``part`` picks one."""

    part: str               #: "train" (the head) or "val" (the tail)
    fraction: float = 0.1

    def frame_range(self, n: int, window: int) -> tuple[int, int]:
        """[lo, hi) of this part in a sequence of ``n`` frames; one too short for both parts trains whole."""
        tail = max(window + 1, int(np.ceil(self.fraction * n)))
        if n - tail < window + 1:
            return (0, n) if self.part == "train" else (n, n)
        return (0, n - tail) if self.part == "train" else (n - tail, n)

    def describe(self) -> str:
        return f"held-in: the last {self.fraction:.0%} of the frames of every training sequence"


@dataclass(frozen=True)
class WindowRef:
    store: int
    sequence: str
    start: int


def channel_stats(store, array: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(mean, std) per channel of a store array, or None when the store has no statistics for it."""
    stats = store.statistics.get(array)
    if not stats:
        return None
    mean = np.asarray(stats["mean"], dtype=np.float32)
    std = np.asarray(stats["std"], dtype=np.float32)
    return mean, np.where(std > 1e-6, std, 1.0).astype(np.float32)


class WindowDataset(Dataset):
    """Windows of T steps over one or more stores, for the chosen sensors only."""

    def __init__(self, stores: Sequence[str | Path], sensors: Sequence[str], window: int = TRAIN.window,
                 stride: int = TRAIN.stride,
                 sequences: Sequence[str] | None = None, split: str | None = None,
                 augment: Augment | None = None, seed: int = TRAIN.seed, allow_incomplete: bool = False,
                 motion_frame: str = DATA.motion_frame, statistics: dict[str, Any] | None = None, cache_mb: int = 0,
                 held_in: HeldInSplit | None = None, scan_prior: bool = False):
        self.paths = [Path(p) for p in stores]
        #: `model.lidar_prior: scan`: each window carries its steps' scan translations (`scan_translation`)
        self.scan_prior = bool(scan_prior) and "lidar" in sensors
        self._scan_priors = ScanPriors()
        self.sensors = list(sensors)
        self.window, self.stride = int(window), int(stride)
        self.augment = augment or Augment()
        self.seed, self.epoch = int(seed), 0
        self.test_degradations: list = []  #: (Degradation, {sequence: frame mask} or None = every frame)
        # ``cache_mb``: arrays kept in memory after their first read (`admbench.store.ReadCache`), split over the
        # stores; windows are read at random places, each read from disk decoding its chunks again.
        per_store = int(cache_mb) * 2**20 // max(1, len(self.paths))
        self._stores = [open_store(p, allow_incomplete=allow_incomplete, cache_bytes=per_store) for p in self.paths]
        if self.augment.mirror_prob and "radar" in self.sensors:
            for path, store in zip(self.paths, self._stores):
                if not symmetric_radar_grid(dict(store.attrs)):
                    raise ConfigError(f"{path}: data.augment.mirror_prob needs a radar BEV grid symmetric in y "
                                      f"(y_min = -y_max), this store's is {store.attrs.get('params', {}).get('radar')}")
        for sensor in self.sensors:
            if sensor not in SENSOR_ARRAYS:
                raise AdmbenchError(f"unknown sensor {sensor!r}; known: {', '.join(SENSOR_ARRAYS)}")
        self.windows: list[WindowRef] = []
        self.sequence_names: list[tuple[int, str]] = []
        self.held_in = held_in
        self._ranges: dict[tuple[int, str], tuple[int, int]] = {}  #: [lo, hi) frames used of each sequence
        for si, store in enumerate(self._stores):
            for name in store.sequences():
                view = store[name]
                if sequences is not None and name not in sequences:
                    continue
                if split is not None and view.attrs.get("split") != split:
                    continue
                for sensor in self.sensors:
                    if SENSOR_ARRAYS[sensor] not in view:
                        raise AdmbenchError(
                            f"{self.paths[si]}: sequence {name!r} has no {SENSOR_ARRAYS[sensor]!r} array for sensor "
                            f"{sensor!r} (it has {', '.join(sorted(view.arrays))}); build the store with that sensor "
                            f"or train without it")
                n = len(view)
                lo, hi = (0, n) if held_in is None else held_in.frame_range(n, self.window)
                if hi - lo < 2:
                    continue   # held-in validation of a sequence too short to split: it trains whole
                self.sequence_names.append((si, name))
                self._ranges[(si, name)] = (lo, hi)
                ok = view.read("frame_valid").astype(bool) if "frame_valid" in view else np.ones(n, bool)
                bad = np.concatenate([[0], np.cumsum(~ok)])  # windows holding an invalid frame are skipped
                for start in range(lo, hi - self.window, self.stride):
                    if bad[start + self.window + 1] == bad[start]:
                        self.windows.append(WindowRef(si, name, start))
        if sequences is not None and (held_in is None or held_in.part == "train"):   # a too-short tail has no val part
            found = {name for _, name in self.sequence_names}
            missing = [s for s in sequences if s not in found]
            if missing:
                there = sorted({q for store in self._stores for q in store.sequences()})
                raise AdmbenchError(f"sequence(s) {', '.join(missing)} not found in {', '.join(map(str, self.paths))} "
                                    f"(it holds {', '.join(there) or 'none'})")
        self._stats = [{s: channel_stats(store, SENSOR_ARRAYS[s]) for s in self.sensors} for store in self._stores]
        if statistics:  # a model's own training statistics: inputs are normalised as they were in training
            trained = {s: (np.asarray(v[0], np.float32), np.asarray(v[1], np.float32)) if v else None
                       for s, v in statistics.get("channels", {}).items()}
            for si, store in enumerate(self._stores):
                if store.attrs.get("dataset") == statistics.get("dataset"):
                    self._stats[si] = {s: trained.get(s, self._stats[si][s]) for s in self.sensors}

        #: per store: rotation from the common body axes to its pose axes (targets are learnt in body axes)
        self.pose_frames = [pose_frame_rotation(store.attrs.get("dataset"), motion_frame) for store in self._stores]
        #: per store: body axes -> the axes targets are in (identity for body targets, C for native ones)
        self._target_axes = [pose_frame_rotation(store.attrs.get("dataset")) @ p.T
                             for store, p in zip(self._stores, self.pose_frames)]
        self._gyro_axes: dict[tuple[int, str], np.ndarray | None] = {}
        self._lidar_axes: dict[tuple[int, str], np.ndarray | None] = {}

    def gyro_axes(self, store_index: int, sequence: str) -> np.ndarray | None:
        """A = C^T R_pose_imu: IMU axes -> the targets' axes (`admbench.windows.gyro_prior`); None where the store
        does not say how its IMU is mounted."""
        key = (store_index, sequence)
        if key not in self._gyro_axes:
            store = self._stores[store_index]
            try:
                r = imu_orientation_in_pose_frame(store.attrs.get("dataset"), dict(store[sequence].attrs))
            except AdmbenchError:
                self._gyro_axes[key] = None
            else:
                self._gyro_axes[key] = self.pose_frames[store_index].T @ r
        return self._gyro_axes[key]

    def lidar_axes(self, store_index: int, sequence: str) -> np.ndarray | None:
        """E (4, 4): the LiDAR's pose in the targets' axes (`admbench.windows.scan_alignment`); None where the store
        does not say where its LiDAR is."""
        key = (store_index, sequence)
        if key not in self._lidar_axes:
            store = self._stores[store_index]
            mount = lidar_pose_in_pose_frame(store.attrs.get("dataset"), dict(store[sequence].attrs))
            axes = np.eye(4)
            axes[:3, :3] = self.pose_frames[store_index]
            self._lidar_axes[key] = None if mount is None else np.linalg.inv(axes) @ mount
        return self._lidar_axes[key]

    def frame_range(self, store_index: int, sequence: str) -> tuple[int, int]:
        """[lo, hi): the frames of a sequence this dataset uses (all of them, unless it is a held-in part)."""
        return self._ranges.get((store_index, sequence)) or (0, len(self._stores[store_index][sequence]))

    def statistics(self) -> dict[str, Any]:
        """The first store's normalisation statistics and dataset, recorded in checkpoints so that prediction
        on another store of the same dataset (a held-out split built separately) normalises as training did."""
        channels = {s: [v[0].tolist(), v[1].tolist()] if v is not None else None for s, v in self._stats[0].items()}
        return {"dataset": self._stores[0].attrs.get("dataset"), "channels": channels}

    def set_epoch(self, epoch: int) -> None:
        """Reseed augmentation for an epoch (the trainer calls it, so resumed runs augment identically)."""
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return len(self.windows)

    def store(self, index: int):
        return self._stores[index]

    def __getitem__(self, index: int | tuple[int, int]) -> dict[str, Any]:
        """Window ``index``; an ``(epoch, index)`` pair (from `EpochIndexSampler`) augments for that epoch."""
        epoch, index = index if isinstance(index, tuple) else (self.epoch, index)
        ref = self.windows[index]
        return self.load(ref.store, ref.sequence, ref.start, self.window, rng=self._rng(index, epoch))

    def _rng(self, index: int, epoch: int | None = None) -> np.random.Generator | None:
        if not self.augment.active:
            return None
        return np.random.default_rng([self.seed, self.epoch if epoch is None else epoch, index])

    def input_shapes(self) -> dict[str, list[int]]:
        """Per-frame (or per-step, for the IMU) shape of each sensor's input; every sequence must agree."""
        shapes: dict[str, list[int]] = {}
        for si, name in self.sequence_names:
            view = self._stores[si][name]
            for sensor in self.sensors:
                shape = list(view.read(SENSOR_ARRAYS[sensor], 0, 1).shape[1:])
                if shapes.setdefault(sensor, shape) != shape:
                    raise AdmbenchError(f"{self.paths[si]}: sequence {name!r} has {sensor} frames of shape "
                                        f"{tuple(shape)}, other sequences {tuple(shapes[sensor])}")
        return shapes


    def load(self, store_index: int, sequence: str, start: int, steps: int,
             rng: np.random.Generator | None = None) -> dict[str, Any]:
        """Window of ``steps`` steps starting at frame ``start``: normalised inputs, validity, targets."""
        view = self._stores[store_index][sequence]
        stop = start + steps + 1
        inputs, valid = {}, {}
        frame_ok = view.read("frame_valid", start, stop).astype(bool) if "frame_valid" in view else None
        degraded = self._draw_degradation(rng)
        mirrored = self._draw_mirror(rng)
        for sensor in self.sensors:
            name = SENSOR_ARRAYS[sensor]
            first = start if sensor in FRAME_STREAMS else start + 1
            raw = view.read(name, first, stop).astype(np.float32)
            require_finite(raw, self.paths[store_index], sequence, first, name)
            flag = np.ones(steps, dtype=bool)
            if sensor == "imu" and "imu_valid" in view:
                flag = view.read("imu_valid", start + 1, stop).astype(bool)
            elif sensor in FRAME_STREAMS:
                ok = np.ones(steps + 1, dtype=bool) if frame_ok is None else frame_ok.copy()
                if VALID_ARRAY[sensor] in view:  # this sensor's own frames (a bad scan or image)
                    ok &= view.read(VALID_ARRAY[sensor], start, stop).astype(bool)
                flag = ok[:-1] & ok[1:]  # a step needs both of its frames
            clean = raw
            if mirrored:
                raw = mirror_sensor(sensor, raw)
            raw = self._degrade_raw(sensor, raw, rng)
            raw = self._apply_degradations(sensor, raw, sequence, start, stop, degraded, rng)
            x = self._normalise(sensor, raw, self._stats[store_index][sensor])
            if sensor == "imu":
                x[~flag] = 0.0  # invalid windows are masked in the router, not fed as data
            elif sensor in FRAME_STREAMS:
                x[~ok] = 0.0  # an invalid sensor frame is masked, not fed as data
            x, flag = self._degrade_normalised(sensor, x, flag, rng)
            if sensor == "lidar" and self.scan_prior and (axes := self.lidar_axes(store_index, sequence)) is not None:
                # the scans' translation per step (`model.lidar_prior`), aligned from the scans as fed (degraded
                # included) before mirroring, then mirrored as the targets are (exact, like the gyro's rotation)
                fed = mirror_sensor(sensor, raw) if mirrored else raw
                key = (str(self.paths[store_index].resolve()), str(view.attrs.get("content_hash", "")), sequence)
                moved = self._scan_priors.window(key, start, clean, fed, flag,
                                                 Projection.of_store(self._stores[store_index].attrs, raw.shape), axes)
                if mirrored:
                    m = self._target_axes[store_index] @ MIRROR_Y @ self._target_axes[store_index].T
                    moved = (moved @ m.T).astype(np.float32)
                inputs["scan_translation"] = torch.from_numpy(np.ascontiguousarray(moved))
            inputs[sensor] = torch.from_numpy(np.ascontiguousarray(x))
            valid[sensor] = torch.from_numpy(flag)
            if sensor == "imu" and (axes := self.gyro_axes(store_index, sequence)) is not None:
                # the gyro's rotation per step from the samples as fed (degraded included): `model.imu_prior`.
                # A mirrored window's is integrated unmirrored, then mirrored as the targets are (exact, where
                # mirroring the samples in the IMU's own axes is not: its calibration is not the body's axes)
                times = view.read("time", start, stop)
                rot = gyro_rotations(mirror_sensor("imu", raw) if mirrored else raw, times, flag, axes)
                if mirrored:
                    still = make_pose(rot, np.zeros(rot.shape[:-1]))   # rotations as motions, no translation
                    rot = mirror_motions(still, self._target_axes[store_index])[:, :3, :3]
                inputs["gyro_rotation"] = torch.from_numpy(np.ascontiguousarray(rot, dtype=np.float32))
        poses = view.read("pose", start, stop)
        target = to_body(relative_motions(poses), self.pose_frames[store_index]).astype(np.float32)
        if mirrored:  # targets are in the body axes unless motion_frame is native (then: the dataset's axes)
            target = mirror_motions(target, self._target_axes[store_index])
        return {"inputs": inputs, "valid": valid, "target": torch.from_numpy(target),
                "sequence": sequence, "start": start, "degraded": str(degraded) if degraded else ""}

    def _draw_mirror(self, rng: np.random.Generator | None) -> bool:
        """Whether this window is mirrored; drawn from its own stream so other augmentations' draws do not move."""
        if rng is None or not self.augment.mirror_prob:
            return False
        return bool(np.random.default_rng(rng.bit_generator.seed_seq.spawn(1)[0]).random() < self.augment.mirror_prob)

    def _draw_degradation(self, rng: np.random.Generator | None):
        """The training degradation of this window (None for a clean one), seeded with the window."""
        from admbench.degrade.window import Degradation

        aug = self.augment
        if rng is None or not (aug.degrade and aug.degrade_prob) or rng.random() >= aug.degrade_prob:
            return None
        return Degradation.parse(aug.degrade[int(rng.integers(len(aug.degrade)))])

    def _apply_degradations(self, sensor: str, raw: np.ndarray, sequence: str, start: int, stop: int,
                            drawn, rng: np.random.Generator | None) -> np.ndarray:
        """The window's drawn training degradation, then test-time ones (``test_degradations``) by frame."""
        if drawn is not None and drawn.sensor == sensor:
            raw = drawn.apply(raw, rng)
        first = start if sensor in FRAME_STREAMS else start + 1
        for d, masks in self.test_degradations:
            if d.sensor != sensor:
                continue
            frames = None if masks is None else masks[sequence][first:stop]
            if frames is None or frames.any():
                raw = d.apply(raw, np.random.default_rng([self.seed, 1009, first]), frames)
        return raw

    @staticmethod
    def _normalise(sensor: str, x: np.ndarray, stats) -> np.ndarray:
        if stats is None:  # a store without statistics: only bring images to [0, 1]
            return x / 255.0 if sensor == "rgb" else x
        mean, std = stats
        shape = (1, -1, 1, 1) if x.ndim == 4 else (1, 1, -1)
        out = (x - mean.reshape(shape)) / std.reshape(shape)
        if sensor == "lidar":
            out[np.broadcast_to((x[:, 3:6] == 0).all(axis=1, keepdims=True), out.shape)] = 0.0  # empty pixels stay 0
        return out.astype(np.float32)

    def _degrade_raw(self, sensor: str, raw: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
        """Physical degradations, applied before normalisation: LiDAR range limit, image darkening."""
        aug = self.augment
        if rng is None:
            return raw
        from admbench.degrade import camera, lidar  # every fault lives in the degradation package

        if sensor == "lidar" and aug.lidar_max_range and rng.random() < aug.lidar_attenuation_prob:
            raw = lidar.range_limit(raw, aug.lidar_max_range)
        if sensor == "rgb" and aug.image_darken_prob and rng.random() < aug.image_darken_prob:
            raw = camera.dark(raw, aug.image_darken)
        return raw

    def _degrade_normalised(self, sensor: str, x: np.ndarray, flag: np.ndarray,
                            rng: np.random.Generator | None) -> tuple[np.ndarray, np.ndarray]:
        """Sensor dropout (masked, never fed as if real) and IMU noise."""
        aug = self.augment
        if rng is None:
            return x, flag
        if aug.sensor_dropout and len(self.sensors) > 1 and rng.random() < aug.sensor_dropout:
            return np.zeros_like(x), np.zeros_like(flag)
        if sensor == "imu" and aug.imu_noise:   # on the normalised samples, as `data.augment.imu_noise` says
            from admbench.degrade.imu import noise_all_axes

            x = noise_all_axes(x, aug.imu_noise, rng)
        return x, flag


class EpochIndexSampler(Sampler):
    """Yields ``(epoch, index)`` pairs from a `DistributedSampler`.

    Loader workers that persist across epochs hold their own copy of the dataset, which never sees
    `WindowDataset.set_epoch`; carrying the epoch with each index keeps their augmentation per epoch.
    """

    def __init__(self, sampler: DistributedSampler):
        self.sampler, self.epoch = sampler, 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)
        self.sampler.set_epoch(epoch)

    def __iter__(self):
        return ((self.epoch, int(i)) for i in self.sampler)

    def __len__(self) -> int:
        return len(self.sampler)
