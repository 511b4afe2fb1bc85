"""The dataset-independent preprocessing run: RawFrames from any reader -> a complete store.

The parent plans the sequences, creates the store's arrays (it alone writes metadata, holding
the store's lock), and hands out shard-aligned blocks to an engine (`engine`: local
processes or Dask). Each block is read, transformed and written where it is computed
(`blocks.run_block`) and comes back as a small record that the parent journals; at the end the
parent sums statistics and counters and marks the store complete. An interrupted run redoes only
the unjournalled blocks. Readers put their own options under ``spec.attrs["params"]``; they are
recorded with the transform parameters, and a resumed run must use the same ones.
"""

from __future__ import annotations

import sys
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from admbench import __version__
from admbench.config.checks import refuse_unknown
from admbench.config.preprocess import StoreParams
from admbench.preprocess.engine import ENGINES, cap_workers, run_dask, run_local
from admbench.preprocess.engine.blocks import Plan, _add_sums, process_frame  # noqa: F401 - process_frame re-exported
from admbench.preprocess.readers.base import DatasetSpec, SequenceSource
from admbench.preprocess.summary import PreprocessSummary
from admbench.preprocess.transforms import get_transform, resolve_params
from admbench.store.format import DEFAULT_SHARD_FRAMES, ArraySpec
from admbench.store.hashing import block_hash, sequence_hash  # noqa: F401 - kept importable from here
from admbench.store.schema import BASE, SENSOR_DATA, VALID_ARRAY
from admbench.store.writer import StoreWriter

ON_ERROR = ("raise", "mark")


def _plan(source: SequenceSource, params: dict[str, Any]) -> Plan:
    arrays = [ArraySpec(a.name, a.shape({}), a.dtype) for a in BASE]
    transforms = {}
    for stream in source.sensors:
        if stream == "imu":
            imu = SENSOR_DATA["imu"]
            arrays += [ArraySpec(imu.name, imu.shape({}), imu.dtype), ArraySpec(VALID_ARRAY["imu"], (), "bool")]
            continue
        tr = get_transform(stream)
        if tr is None:
            raise RuntimeError(f"no transform registered for sensor stream {stream!r}")
        transforms[stream] = tr
        arrays += [ArraySpec(o.name, tuple(o.frame_shape(params[stream])), o.dtype, o.image) for o in tr.outputs]
        arrays.append(ArraySpec(VALID_ARRAY[stream], (), "bool"))
    return Plan(source, arrays, transforms)


def _stats(sums: list[list[float]]) -> dict[str, list[float]]:
    count, total, sq = (np.asarray(row, dtype=np.float64) for row in sums)
    safe = np.maximum(count, 1.0)
    mean = total / safe
    std = np.sqrt(np.maximum(sq / safe - mean * mean, 0.0))
    return {"mean": mean.tolist(), "std": std.tolist(), "count": count.astype(int).tolist()}


def with_suggestions(spec: DatasetSpec, params: dict[str, Any] | None) -> dict[str, Any]:
    """The caller's parameters over the reader's suggested ones (`DatasetSpec.suggested_params`)."""
    merged = {k: (dict(v) if isinstance(v, dict) else v) for k, v in (params or {}).items()}
    for stream, suggested in spec.suggested_params.items():
        merged[stream] = {**suggested, **(merged.get(stream) or {})}
    return merged


@dataclass(frozen=True)
class PreprocessRequest:
    """What `run_preprocess` builds from what, and how: every sequence of ``spec`` into the store ``out_store``.

    ``on_error="mark"`` turns a frame whose reading fails with `InputError` into an invalid frame of the failing
    sensor (``<sensor>_valid`` False; time and pose kept when readable; ``frame_valid`` False when they are not)
    instead of stopping the run. ``engine``: "local" (``workers`` processes) or "dask" (the cluster at
    ``dask_address``, else a LocalCluster of ``workers`` processes); either way at most one worker per usable CPU
    core and per block to write (`engines.cap_workers`, with a notice when ``workers`` is more than the cores).
    ``overwrite`` replaces only an admbench store that holds none of ``spec.inputs`` and ``inputs``. ``echo``
    gets the notices (default: stderr).
    """

    spec: DatasetSpec
    out_store: str | Path
    workers: int = 1
    resume: bool = True
    overwrite: bool = False
    progress: bool = True
    on_error: str = "raise"
    engine: str = "local"
    dask_address: str | None = None
    echo: Callable[[str], None] | None = None
    inputs: Sequence[str | Path | None] = ()


def run_preprocess(params: dict[str, Any] | None, request: PreprocessRequest) -> PreprocessSummary:
    """Build (or resume) the store ``request.out_store`` from every sequence of ``request.spec``.

    ``params``: per-stream transform parameters ({"lidar": {...}, "rgb": {...}}; defaults filled
    in) and ``{"store": {"shard_frames": n}}``; recorded in the store. The store is complete on return.
    """
    spec, out_store, workers, on_error, engine = (request.spec, request.out_store, request.workers,
                                                  request.on_error, request.engine)
    resume, overwrite, progress, dask_address, inputs = (request.resume, request.overwrite, request.progress,
                                                         request.dask_address, request.inputs)
    echo = request.echo
    if on_error not in ON_ERROR:
        raise ValueError(f"on_error must be one of {ON_ERROR}")
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}")
    echo = echo or (lambda line: print(line, file=sys.stderr))
    t0 = _time.perf_counter()
    streams = sorted({s for src in spec.sources for s in src.sensors})
    params = resolve_params(streams, with_suggestions(spec, params))
    refuse_unknown(StoreParams, "store", params.setdefault("store", {}))
    params["store"].setdefault("shard_frames", DEFAULT_SHARD_FRAMES)
    recorded = {**params, "reader": spec.attrs.get("params", {}), "on_error": on_error}
    plans = [_plan(src, params) for src in spec.sources]
    names = [src.name for src in spec.sources]
    if len(set(names)) != len(names):
        raise RuntimeError(f"duplicate sequence names in {names}")

    writer = StoreWriter(out_store, dataset=spec.dataset, params=recorded, resume=resume, overwrite=overwrite,
                         shard_frames=params["store"]["shard_frames"], inputs=[*spec.inputs, *inputs])
    if writer.lock.notice:
        echo(f"notice: {writer.lock.notice}")
    try:
        for plan in plans:
            writer.sequence(plan.source.name, len(plan.source), plan.arrays, plan.source.attrs())
        tasks = [(si, start, stop) for si, plan in enumerate(plans)
                 for start, stop in writer.pending_blocks(plan.source.name)]
        total = sum(len(p.source) for p in plans)
        todo = sum(stop - start for _, start, stop in tasks)
        from tqdm import tqdm

        if engine == "local" or not dask_address:
            workers, notice = cap_workers(workers, len(tasks))
            if notice:
                echo(f"notice: {notice}")
        bar = tqdm(total=total, initial=total - todo, unit="frame", disable=not progress, dynamic_ncols=True,
                   desc=f"preprocess {spec.dataset}")
        if engine == "dask":
            records = run_dask(plans, writer.path, tasks, params, on_error, workers, dask_address, echo)
        else:
            records = run_local(plans, writer.path, tasks, params, on_error, workers)
        timing: dict[str, float] = {}
        try:
            for record in records:
                for key, val in record.pop("timing", {}).items():
                    timing[key] = timing.get(key, 0.0) + val
                start, stop = record.pop("start"), record.pop("stop")
                writer.journal(record.pop("sequence"), start, stop, record)
                bar.update(stop - start)
        finally:
            bar.close()
        summary = _finish(writer, spec, plans, recorded, t0, todo)
        summary.timing = timing
        return summary
    finally:
        writer.close()


def _finish(writer: StoreWriter, spec: DatasetSpec, plans: list[Plan], recorded: dict[str, Any], t0: float,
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
        sensor_invalid: dict[str, dict[str, str]] = {}
        for b in blocks:
            for key, val in b["counters"].items():
                counters[key] = counters.get(key, 0.0) + val
            invalid.update(b["invalid"])
            for stream, frames in b.get("sensor_invalid", {}).items():
                sensor_invalid.setdefault(stream, {}).update(frames)
            _add_sums(all_sums, b["sums"])
        group = writer.root[name]
        times = group["time"][:]
        valid = group["frame_valid"][:]
        dt = np.diff(times[valid]) if valid.sum() > 1 else np.zeros(0)
        gaps = int(np.sum(dt > 1.5 * np.median(dt))) if dt.size else 0
        imu_invalid = int(np.sum(~group["imu_valid"][:])) if "imu" in plan.source.sensors else None
        seq_attrs[name] = {"counters": counters, "invalid_frames": invalid, "invalid_sensor_frames": sensor_invalid,
                           "time_gaps": gaps, "imu_invalid_windows": imu_invalid}
        summary.add_sequence(name, len(plan.source), invalid, imu_invalid, gaps, counters, sensor_invalid)
    statistics = {arr: _stats(s) for arr, s in sorted(all_sums.items())}
    provenance = {"admbench_version": __version__, "dataset": spec.dataset,
                  **{k: v for k, v in spec.attrs.items() if k != "params"}}
    writer.finish({"statistics": statistics, "provenance": provenance,
                   "summary": summary.totals_for_attrs()}, seq_attrs)
    summary.bytes_written = sum(p.stat().st_size for p in Path(writer.path).rglob("*") if p.is_file())
    summary.seconds = _time.perf_counter() - t0
    return summary
