"""The dataset-independent preprocessing run: RawFrames from any reader -> a complete store.

Worker processes read and transform frames (`SequenceSource.frame` + the registered sensor
transforms); the parent alone writes, one shard-aligned block at a time, through `StoreWriter`,
so an interrupted run resumes to the same arrays. Readers put their own options under
``spec.attrs["params"]``; they are recorded with the transform parameters, and a resumed run
must use the same ones.
"""

from __future__ import annotations

import hashlib
import multiprocessing as mp
import time as _time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator

import numpy as np

from admbench import __version__
from admbench.errors import InputError
from admbench.preprocess.base import DatasetSpec, SequenceSource
from admbench.preprocess.summary import PreprocessSummary
from admbench.preprocess.transforms import SensorTransform, get_transform, resolve_params
from admbench.store.format import DEFAULT_SHARD_FRAMES, ArraySpec
from admbench.store.writer import StoreWriter

#: Arrays every sequence holds, whatever its sensors.
BASE_ARRAYS = (ArraySpec("time", (), "float64"), ArraySpec("pose", (4, 4), "float64"),
               ArraySpec("frame_valid", (), "bool"))
IMU_ARRAYS = (ArraySpec("imu", (16, 6), "float32"), ArraySpec("imu_valid", (), "bool"))
ON_ERROR = ("raise", "mark")


@dataclass
class _Plan:
    """What to build for one sequence: its arrays and the transform per stream."""

    source: SequenceSource
    arrays: list[ArraySpec]
    transforms: dict[str, SensorTransform]


def _plan(source: SequenceSource, params: dict[str, Any]) -> _Plan:
    arrays = list(BASE_ARRAYS)
    transforms: dict[str, SensorTransform] = {}
    for stream in source.sensors:
        if stream == "imu":
            arrays += IMU_ARRAYS
            continue
        tr = get_transform(stream)
        if tr is None:
            raise RuntimeError(f"no transform registered for sensor stream {stream!r}")
        transforms[stream] = tr
        arrays += [ArraySpec(o.name, tuple(o.frame_shape(params[stream])), o.dtype, o.image) for o in tr.outputs]
    return _Plan(source, arrays, transforms)


# Worker state, inherited through fork (sources need not be picklable).
_PLANS: list[_Plan] = []
_PARAMS: dict[str, Any] = {}
_ON_ERROR = "raise"


def _channel_sums(values: np.ndarray, mask: np.ndarray | None) -> list[list[float]]:
    """[count, sum, sum of squares] per channel (axis 0) over the masked cells, in float64."""
    flat = values.reshape(values.shape[0], -1).astype(np.float64)
    if mask is not None:
        flat = flat[:, mask.reshape(-1)]
    return [[float(flat.shape[1])] * flat.shape[0], flat.sum(axis=1).tolist(), (flat * flat).sum(axis=1).tolist()]


def process_frame(plan: _Plan, k: int, params: dict[str, Any], on_error: str = "raise") -> dict[str, Any]:
    """Read and transform frame k: stored arrays, statistics sums, counters, validity."""
    try:
        frame = plan.source.frame(k)
        reason = frame.invalid_reason
        out, sums, counters = _transform(plan, frame, k, params, reason)
    except InputError as exc:
        if on_error != "mark":
            raise
        reason, frame = str(exc), None
        out, sums, counters = _transform(plan, None, k, params, reason)
    return {"arrays": out, "sums": sums, "counters": counters, "reason": reason}


def _transform(plan: _Plan, frame, k: int, params: dict[str, Any], reason: str | None):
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
                out["imu_valid"][...] = bool(frame.imu_valid)
            if frame.imu_valid and reason is None:
                sums["imu"] = _channel_sums(out["imu"].T, None)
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
        for o in tr.outputs:
            val = np.asarray(arrays[o.name])
            if val.shape != specs[o.name].frame_shape:
                raise RuntimeError(f"transform {stream} gave {o.name} of shape {val.shape}, "
                                   f"expected {specs[o.name].frame_shape}")
            out[o.name] = val.astype(o.dtype, copy=False)
            if o.stats_mask is not None and reason is None:
                sums[o.name] = _channel_sums(out[o.name], o.stats_mask(out[o.name]))
    return out, sums, counters


def _work(job: tuple[int, int]) -> dict[str, Any]:
    si, k = job
    return process_frame(_PLANS[si], k, _PARAMS, _ON_ERROR)


def _block_record(results: list[dict[str, Any]], start: int, names: list[str]) -> tuple[dict[str, np.ndarray], dict]:
    data = {name: np.stack([r["arrays"][name] for r in results]) for name in names}
    sums: dict[str, list[list[float]]] = {}
    counters: dict[str, float] = {}
    for r in results:
        for name, s in r["sums"].items():
            acc = sums.setdefault(name, [[0.0] * len(s[0]) for _ in range(3)])
            for row in range(3):
                acc[row] = [a + b for a, b in zip(acc[row], s[row])]
        for key, val in r["counters"].items():
            counters[key] = counters.get(key, 0.0) + val
    invalid = {str(start + i): r["reason"] for i, r in enumerate(results) if r["reason"] is not None}
    return data, {"hash": block_hash(data), "sums": sums, "counters": counters, "invalid": invalid}


def block_hash(data: dict[str, np.ndarray]) -> str:
    """Content hash of one block of arrays (as journalled by the writer; recomputed by the checker)."""
    digest = hashlib.sha256()
    for name in sorted(data):
        digest.update(name.encode())
        digest.update(np.ascontiguousarray(data[name]).tobytes())
    return digest.hexdigest()


def sequence_hash(block_hashes: Iterable[str]) -> str:
    """Content hash of a sequence: sha256 over its block hashes in frame order."""
    return hashlib.sha256("".join(block_hashes).encode()).hexdigest()


def _stats(sums: list[list[float]]) -> dict[str, list[float]]:
    count, total, sq = (np.asarray(row, dtype=np.float64) for row in sums)
    safe = np.maximum(count, 1.0)
    mean = total / safe
    std = np.sqrt(np.maximum(sq / safe - mean * mean, 0.0))
    return {"mean": mean.tolist(), "std": std.tolist(), "count": count.astype(int).tolist()}


def _frames(jobs: list[tuple[int, int]], workers: int) -> Iterator[dict[str, Any]]:
    if workers <= 1:
        for job in jobs:
            yield _work(job)
        return
    ctx = mp.get_context("fork")
    with ctx.Pool(workers) as pool:
        yield from pool.imap(_work, jobs, chunksize=2)


def run_preprocess(spec: DatasetSpec, out_store: str | Path, params: dict[str, Any] | None = None, *,
                   workers: int = 1, resume: bool = True, overwrite: bool = False, progress: bool = True,
                   on_error: str = "raise") -> PreprocessSummary:
    """Build (or resume) the store at `out_store` from every sequence of `spec`.

    ``params``: per-stream transform parameters ({"lidar": {...}, "rgb": {...}}; defaults filled
    in) and ``{"store": {"shard_frames": n}}``. ``on_error="mark"`` turns a frame whose reading
    fails with `InputError` into an invalid frame (``frame_valid`` False, reason in attrs)
    instead of stopping the run. Returns the summary; the store is complete on return.
    """
    global _PLANS, _PARAMS, _ON_ERROR
    if on_error not in ON_ERROR:
        raise ValueError(f"on_error must be one of {ON_ERROR}")
    t0 = _time.perf_counter()
    streams = sorted({s for src in spec.sources for s in src.sensors})
    params = resolve_params(streams, params)
    params.setdefault("store", {}).setdefault("shard_frames", DEFAULT_SHARD_FRAMES)
    recorded = {**params, "reader": spec.attrs.get("params", {}), "on_error": on_error}
    plans = [_plan(src, params) for src in spec.sources]
    names = [src.name for src in spec.sources]
    if len(set(names)) != len(names):
        raise RuntimeError(f"duplicate sequence names in {names}")

    writer = StoreWriter(out_store, dataset=spec.dataset, params=recorded, resume=resume, overwrite=overwrite,
                         shard_frames=params["store"]["shard_frames"])
    for plan in plans:
        writer.sequence(plan.source.name, len(plan.source), plan.arrays, plan.source.attrs())
    block = writer.shard_frames
    jobs = [(si, k) for si, plan in enumerate(plans) for k in range(writer.frames_done(plan.source.name),
                                                                       len(plan.source))]
    total = sum(len(p.source) for p in plans)
    _PLANS, _PARAMS, _ON_ERROR = plans, params, on_error
    from tqdm import tqdm

    bar = tqdm(total=total, initial=total - len(jobs), unit="frame", disable=not progress, dynamic_ncols=True,
               desc=f"preprocess {spec.dataset}")
    buffer: list[dict[str, Any]] = []
    try:
        for (si, k), result in zip(jobs, _frames(jobs, workers)):
            buffer.append(result)
            plan = plans[si]
            n = len(plan.source)
            if len(buffer) == block or k == n - 1:
                start = k + 1 - len(buffer)
                data, record = _block_record(buffer, start, [a.name for a in plan.arrays])
                writer.write_block(plan.source.name, start, data, record)
                buffer = []
            bar.update(1)
    finally:
        bar.close()
        _PLANS = []
    return _finish(writer, spec, plans, recorded, t0, len(jobs))


def _finish(writer: StoreWriter, spec: DatasetSpec, plans: list[_Plan], recorded: dict[str, Any], t0: float,
            frames_this_run: int) -> PreprocessSummary:
    all_sums: dict[str, list[list[float]]] = {}
    seq_attrs: dict[str, dict[str, Any]] = {}
    summary = PreprocessSummary(dataset=spec.dataset, store=str(writer.path), warnings=list(spec.warnings),
                                frames_this_run=frames_this_run, resumed_frames=writer.resumed_frames)
    for plan in plans:
        name = plan.source.name
        blocks = writer.blocks(name)
        counters: dict[str, float] = {}
        invalid: dict[str, str] = {}
        for b in blocks:
            for key, val in b["counters"].items():
                counters[key] = counters.get(key, 0.0) + val
            invalid.update(b["invalid"])
            for arr, s in b["sums"].items():
                acc = all_sums.setdefault(arr, [[0.0] * len(s[0]) for _ in range(3)])
                for row in range(3):
                    acc[row] = [a + c for a, c in zip(acc[row], s[row])]
        group = writer.root[name]
        times = group["time"][:]
        valid = group["frame_valid"][:]
        dt = np.diff(times[valid]) if valid.sum() > 1 else np.zeros(0)
        gaps = int(np.sum(dt > 1.5 * np.median(dt))) if dt.size else 0
        imu_invalid = int(np.sum(~group["imu_valid"][:])) if "imu" in plan.source.sensors else None
        seq_attrs[name] = {"content_hash": sequence_hash(b["hash"] for b in blocks), "counters": counters,
                           "invalid_frames": invalid, "time_gaps": gaps, "imu_invalid_windows": imu_invalid}
        summary.add_sequence(name, len(plan.source), invalid, imu_invalid, gaps, counters)
    statistics = {arr: _stats(s) for arr, s in sorted(all_sums.items())}
    provenance = {"admbench_version": __version__, "dataset": spec.dataset,
                  **{k: v for k, v in spec.attrs.items() if k != "params"}}
    writer.finish({"statistics": statistics, "provenance": provenance,
                   "summary": summary.totals_for_attrs()}, seq_attrs)
    summary.bytes_written = sum(p.stat().st_size for p in Path(writer.path).rglob("*") if p.is_file())
    summary.seconds = _time.perf_counter() - t0
    return summary
