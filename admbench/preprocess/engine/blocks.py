"""One block of one sequence, done where it is computed: read, transform, write its shards.

`run_block` is the unit of work of every engine (local processes, Dask workers): it reads the
frames of one shard-aligned block, applies the sensor transforms, writes the block's shard files
of every array straight into the store and returns a small record (per-array content hashes,
statistics sums, counters, invalid frames, time per stage). No frame arrays leave the worker.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from admbench.errors import InputError
from admbench.preprocess.engine.worker_setup import frame_worker
from admbench.preprocess.float16 import to_float32
from admbench.preprocess.readers.base import SequenceSource
from admbench.preprocess.transforms import SensorTransform
from admbench.store.format import ArraySpec
from admbench.store.schema import VALID_ARRAY
from admbench.store.writer import write_block_arrays


@dataclass
class Plan:
    """What to build for one sequence: its arrays and the transform per stream."""

    source: SequenceSource
    arrays: list[ArraySpec]
    transforms: dict[str, SensorTransform]


def _channel_sums(values: np.ndarray, mask: np.ndarray | None) -> list[list[float]]:
    """[count, sum, sum of squares] per channel (axis 0) over the masked cells, accumulated in float64.

    The mask multiplies instead of selecting: no gather of the masked cells, half the time per frame.
    """
    flat = to_float32(values.reshape(values.shape[0], -1))
    if mask is None:
        count, weighted = float(flat.shape[1]), flat
    else:
        m = mask.reshape(-1).astype(np.float32)
        count, weighted = float(m.sum(dtype=np.float64)), flat * m
    return [[count] * flat.shape[0], weighted.sum(axis=1, dtype=np.float64).tolist(),
            np.einsum("ij,ij->i", weighted, flat, dtype=np.float64).tolist()]


def _narrowed(source: SequenceSource, streams: tuple[str, ...]) -> SequenceSource:
    """A shallow copy of `source` that reads only `streams` (sources read only their `sensors`)."""
    other = copy.copy(source)
    other.sensors = streams
    return other


def read_frame(source: SequenceSource, k: int, on_error: str) -> tuple[Any, str | None, dict[str, str]]:
    """(frame or None, frame-level reason, {stream: reason}) for frame k.

    With ``on_error="mark"`` a frame that fails to read is read again stream by stream, so that a
    bad image or scan costs only that sensor's frame: time and pose stay as read.
    """
    try:
        frame = source.frame(k)
        return frame, frame.invalid_reason, {}
    except InputError as exc:
        if on_error != "mark":
            raise
        whole = str(exc)
    keep = tuple(s for s in source.sensors if s == "imu")  # in-memory windows, never the failing part
    try:
        frame = _narrowed(source, keep).frame(k)
    except InputError:
        return None, whole, {}
    bad: dict[str, str] = {}
    for stream in source.sensors:
        if stream in keep:
            continue
        try:
            got = _narrowed(source, (stream,)).frame(k)
        except InputError as exc:
            bad[stream] = str(exc)
            continue
        for field in ("points", "rgb", "radar"):
            if getattr(got, field) is not None:
                setattr(frame, field, getattr(got, field))
    if not bad:  # fails as a whole only: keep the frame-level verdict
        return None, whole, {}
    return frame, frame.invalid_reason, bad


def process_frame(plan: Plan, k: int, params: dict[str, Any], on_error: str = "raise",
                  timing: dict[str, float] | None = None) -> dict[str, Any]:
    """Read and transform frame k: stored arrays, statistics sums, counters, validity."""
    t0 = time.perf_counter()
    frame, reason, sensor_bad = read_frame(plan.source, k, on_error)
    t1 = time.perf_counter()
    out, sums, counters = _transform(plan, frame, k, params, reason, sensor_bad)
    if timing is not None:
        timing["read"] = timing.get("read", 0.0) + t1 - t0
        timing["transform"] = timing.get("transform", 0.0) + time.perf_counter() - t1
    return {"arrays": out, "sums": sums, "counters": counters, "reason": reason, "sensor_invalid": sensor_bad}


def _transform(plan: Plan, frame, k: int, params: dict[str, Any], reason: str | None,
               sensor_bad: dict[str, str]):
    specs = {a.name: a for a in plan.arrays}
    out: dict[str, np.ndarray] = {name: np.zeros(a.frame_shape, a.dtype) for name, a in specs.items()}
    sums: dict[str, list[list[float]]] = {}
    counters: dict[str, float] = {}
    if frame is None:
        out["time"][...] = np.nan
        out["pose"][...] = np.nan
        return out, sums, counters
    out["time"][...] = frame.time
    out["pose"][...] = np.asarray(frame.pose, dtype=np.float64)
    out["frame_valid"][...] = reason is None
    for stream in plan.source.sensors:
        if stream == "imu":
            if frame.imu is not None:
                out["imu"][...] = frame.imu
            ok = bool(frame.imu_valid) and frame.imu is not None and reason is None
            out["imu_valid"][...] = ok
            if ok:
                sums["imu"] = _channel_sums(out["imu"].T, None)
            continue
        if stream in sensor_bad:
            continue
        tr = plan.transforms[stream]
        raw = getattr(frame, tr.field)
        if raw is None:
            if reason is None:
                raise InputError(f"the reader delivered no {tr.field} for the {stream} stream", frame=k)
            continue
        arrays, c = tr.apply(raw, params[stream])
        for key, val in c.items():
            counters[f"{stream}.{key}"] = float(val)
        ok = reason is None
        if stream == "lidar" and c.get("filled", 1) == 0:
            p = params["lidar"]
            sensor_bad["lidar"] = (f"no LiDAR point within [{p['min_range']}, {p['max_range']}] m "
                                   "(wrong units or a blocked sensor?)")
            counters["lidar.empty_scans"] = 1.0
            ok = False
        for o in tr.outputs:
            val = np.asarray(arrays[o.name])
            if val.shape != specs[o.name].frame_shape:
                raise RuntimeError(f"transform {stream} gave {o.name} of shape {val.shape}, "
                                   f"expected {specs[o.name].frame_shape}")
            out[o.name] = val.astype(o.dtype, copy=False)
            if o.stats_mask is not None and ok:
                sums[o.name] = _channel_sums(out[o.name], o.stats_mask(out[o.name]))
        out[VALID_ARRAY[stream]][...] = ok
    return out, sums, counters


def _add_sums(acc: dict[str, list[list[float]]], sums: dict[str, list[list[float]]]) -> None:
    for name, s in sums.items():
        have = acc.setdefault(name, [[0.0] * len(s[0]) for _ in range(3)])
        for row in range(3):
            have[row] = [a + b for a, b in zip(have[row], s[row])]


def run_block(plan: Plan, store: str | Path, start: int, stop: int, params: dict[str, Any],
              on_error: str = "raise", worker_process: bool = False) -> dict[str, Any]:
    """Frames [start, stop) of `plan`'s sequence -> its shard files in `store`; returns the block record."""
    if worker_process:
        frame_worker()
    timing: dict[str, float] = {}
    results = [process_frame(plan, k, params, on_error, timing) for k in range(start, stop)]
    t0 = time.perf_counter()
    data = {a.name: np.stack([r["arrays"][a.name] for r in results]) for a in plan.arrays}
    sums: dict[str, list[list[float]]] = {}
    counters: dict[str, float] = {}
    sensor_invalid: dict[str, dict[str, str]] = {}
    for i, r in enumerate(results):
        _add_sums(sums, r["sums"])
        for key, val in r["counters"].items():
            counters[key] = counters.get(key, 0.0) + val
        for stream, why in r["sensor_invalid"].items():
            sensor_invalid.setdefault(stream, {})[str(start + i)] = why
    invalid = {str(start + i): r["reason"] for i, r in enumerate(results) if r["reason"] is not None}
    t1 = time.perf_counter()
    hashes = write_block_arrays(store, plan.source.name, start, data)
    timing["write"] = time.perf_counter() - t1
    timing["stack"] = t1 - t0
    return {"sequence": plan.source.name, "start": start, "stop": stop, "hashes": hashes, "sums": sums,
            "counters": counters, "invalid": invalid, "sensor_invalid": sensor_invalid, "timing": timing}
