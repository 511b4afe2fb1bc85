"""Shared part of the preprocessing benchmarks: one spec through every engine, in one process.

Prints frames/s for local 1 and 2 workers, Dask LocalCluster 1 and 2 workers and, as "deployed",
a `dask scheduler` + `dask worker` programs deployment on 127.0.0.1 (its start not timed: it runs
before admbench does), each run in a
fresh interpreter (as a CLI run is; a fork pool started after this process itself compressed
blocks can hang), the ratio 2 workers / 1 worker per engine, and where one frame's time goes in the workers:
read, transforms, compression, write (disk + content hash), measured by the pipeline's own per-stage timers; and
each Dask configuration's rate against the local engine's at the same number of workers.
"""

from __future__ import annotations

import contextlib
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

CONFIGS = (("local", 1), ("local", 2), ("dask", 1), ("dask", 2))


def compression_seconds(store: Path, sequence: str, frames: int) -> float:
    """Seconds the store's codecs take to encode its first block of every array (decoded, re-encoded)."""
    import zarr

    group = zarr.open_group(str(store), mode="r")[sequence]
    total = 0.0
    for _, arr in group.arrays():
        data = arr[:frames]
        scratch = zarr.create_array(store=zarr.storage.MemoryStore(), shape=data.shape, dtype=data.dtype,
                                    chunks=arr.chunks, shards=arr.shards, compressors=arr.compressors,
                                    fill_value=0, config={"write_empty_chunks": True})
        t = time.perf_counter()
        scratch[:] = data
        total += time.perf_counter() - t
    return total


def compare_engines(make_spec: Callable[[], Any], params: dict[str, Any], label: str,
                    configs=CONFIGS) -> dict[tuple[str, int], float]:
    """Run `make_spec()` through each (engine, workers); print rates, ratios and the per-frame breakdown."""
    from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess

    rates: dict[tuple[str, int], float] = {}
    for engine, workers in configs:
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "s.zarr"
            spec = make_spec()
            lines: list[str] = []
            with _deployment(engine, workers) as address:
                t = time.perf_counter()
                s = run_preprocess(params, PreprocessRequest(spec, out, workers=workers, progress=False,
                                                             engine="dask" if address else engine,
                                                             dask_address=address, echo=lines.append))
                wall = time.perf_counter() - t
            rates[(engine, workers)] = s.frames / wall
            print(f"{label}: {engine:5s} {workers} worker(s): {s.frames / wall:6.1f} frames/s "
                  f"({s.frames} frames, {wall:.1f} s wall, {s.bytes_written / s.frames / 1e3:.0f} kB/frame)")
            if (engine, workers) == ("local", 1):
                n = s.frames
                shard = params.get("store", {}).get("shard_frames", 64)
                comp = compression_seconds(out, spec.sources[0].name, shard) / min(shard, len(spec.sources[0]))
                tm = {k: v / n for k, v in s.timing.items()}
                write = max(tm.get("write", 0.0) - comp, 0.0)
                print(f"  per frame, 1 worker: read {tm.get('read', 0) * 1e3:.1f} ms, transforms "
                      f"{tm.get('transform', 0) * 1e3:.1f} ms, stacking {tm.get('stack', 0) * 1e3:.1f} ms, "
                      f"compression {comp * 1e3:.1f} ms, write + hash {write * 1e3:.1f} ms; "
                      f"parent (journal, finish, start-up) {(wall / n - sum(tm.values())) * 1e3:.1f} ms")
        print(f"RATE {engine} {workers} {rates[(engine, workers)]}", flush=True)
    return rates


@contextlib.contextmanager
def _deployment(engine: str, workers: int):
    """The scheduler address of a command-line Dask deployment for engine "deployed", else None."""
    if engine != "deployed":
        yield None
        return
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from tests.dask_deployment import dask_deployment

    with dask_deployment(workers) as address:
        yield address


def run_isolated(script: str, configs, extra: list[str]) -> dict[tuple[str, int], float]:
    """Each (engine, workers) as `script --one ENGINE:WORKERS ...` in its own interpreter; print ratios."""
    rates: dict[tuple[str, int], float] = {}
    for engine, workers in configs:
        out = subprocess.run([sys.executable, script, "--one", f"{engine}:{workers}", *extra], check=True,
                             capture_output=True, text=True, timeout=1200).stdout
        for line in out.splitlines():
            if line.startswith("RATE "):
                _, e, w, r = line.split()
                rates[(e, int(w))] = float(r)
            else:
                print(line, flush=True)
    for engine in sorted({e for e, _ in configs}):
        if (engine, 1) in rates and (engine, 2) in rates:
            print(f"{engine}: 2 workers / 1 worker = x{rates[(engine, 2)] / rates[(engine, 1)]:.2f}")
    for (engine, workers), rate in sorted(rates.items()):
        if engine != "local" and ("local", workers) in rates:
            print(f"{engine} / local at {workers} worker(s) = x{rate / rates[('local', workers)]:.2f} "
                  "(target >= 0.8)")
    return rates
