"""Where blocks run: processes on this machine (`local`) or a Dask cluster (`dask`).

Both take the same tasks — (plan index, start, stop) of one shard-aligned block — run
`blocks.run_block` on them and yield the records as blocks finish, in any order. The store
bytes do not depend on the engine or the number of workers. Dask reruns the task of a worker
that dies; the parent journals only finished blocks, so nothing is counted twice. The Dask side
lives in `dask_cluster.py`.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

from admbench.cpus import usable_cpus
from admbench.preprocess.engine.blocks import Plan, run_block
from admbench.preprocess.engine.dask_cluster import run_dask  # noqa: F401 - both engines importable from here
from admbench.preprocess.engine.forked_blocks import Task, forked_pool, run_task
from admbench.preprocess.engine.worker_setup import keep_large_blocks

ENGINES = ("local", "dask")

def check_engine(engine: str, dask_address: str | None) -> None:
    """Refuse engine options that cannot work (preprocessing and the benchmark), before any data is read."""
    from admbench.errors import ConfigError

    if engine not in ENGINES:
        raise ConfigError(f"--engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if dask_address and engine != "dask":
        raise ConfigError("--dask-address needs --engine dask")


def cap_workers(requested: int, blocks: int) -> tuple[int, str | None]:
    """Worker processes to start, the same for both engines: at most one per usable core and per block to write.

    Returns the count and, when ``requested`` was more than the usable cores, a notice saying so
    (fewer blocks than workers is not worth a notice: the extra workers would have nothing to do).
    """
    if requested < 1:
        from admbench.errors import ConfigError

        raise ConfigError(f"--workers must be at least 1, got {requested}")
    cores = usable_cpus()
    n = max(1, min(requested, cores, blocks))
    notice = (f"--workers {requested} is more than the {cores} usable CPU core(s); using {min(requested, cores)} "
              "worker process(es)") if requested > cores else None
    return n, notice


def run_local(plans: list[Plan], store: Path, tasks: list[Task], params: dict[str, Any], on_error: str,
              workers: int) -> Iterator[dict[str, Any]]:
    """Blocks in this process (workers=1) or in `workers` forked processes."""
    if workers <= 1 or len(tasks) <= 1:
        keep_large_blocks()   # this process is the worker
        for si, start, stop in tasks:
            yield run_block(plans[si], str(store), start, stop, params, on_error)
        return
    with forked_pool(plans, store, params, on_error, min(workers, len(tasks))) as pool:
        yield from pool.imap_unordered(run_task, tasks, chunksize=1)
