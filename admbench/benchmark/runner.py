"""Plan the cells, keep the finished ones, compute the rest: here, in forked worker processes (``workers`` > 1)
or as tasks of a Dask cluster (``engine="dask"``, `dask_cells`)."""

from __future__ import annotations

import multiprocessing
import signal
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from admbench.benchmark.cells import (
    Cell,
    fingerprint,
    read_cell,
    remove_killed_cells_leftovers,
    run_cell,
    store_identity,
)
from admbench.benchmark.method_base import Job, Method
from admbench.cpus import usable_cpus
from admbench.degrade import conditions
from admbench.errors import AdmbenchError, ConfigError
from admbench.preprocess.engine import check_engine
from admbench.sensor_sets import SENSOR_NAMES


@dataclass
class CellPlan:
    """The benchmark's cells to compute, and the (method, condition) pairs left out as unaffected (the
    preprocessing's per-sequence plan is `admbench.preprocess.engine.blocks.Plan`, another thing)."""

    cells: list[Cell] = field(default_factory=list)
    unaffected: dict[tuple[str, str], str] = field(default_factory=dict)   #: (method key, condition) -> why


def plan_cells(methods: list[Method], names: list[str], severities: list[str],
               condition_seeds: list[int] | tuple[int, ...] = (0,)) -> CellPlan:
    """Every (method, replicate, condition, severity, condition seed) cell to compute (the clean condition draws
    nothing: one cell per replicate); a condition that changes none of a method's sensors is recorded as
    unaffected (the method's input is exactly the clean one) instead."""
    plan = CellPlan()
    for m in methods:
        for name in names:
            cond = conditions.get(name)
            if name != conditions.CLEAN:
                if m.clean_only:
                    plan.unaffected[(m.key, name)] = "clean data only"
                    continue
                if not set(cond.sensors) & set(m.sensors):
                    plan.unaffected[(m.key, name)] = "n/a (no " + "/".join(SENSOR_NAMES.get(s, s)
                                                                           for s in cond.sensors) + ")"
                    continue
            for rep in m.replicates:
                for sev in conditions.severities_of(name, severities):
                    for seed in conditions.seeds_of(name, sev, condition_seeds):
                        plan.cells.append(Cell(m, rep, name, sev, int(seed)))
    return plan


#: A forked worker's cells, set by its initializer from its own arguments (never in the parent process).
_worker_tasks: list[tuple] = []


def _init_worker(threads: int, tasks: list[tuple]) -> None:
    """A forked worker's start: its torch threads, and the cells it may be asked for. ``tasks`` reaches the
    worker as a fork-inherited argument (methods and jobs need not be picklable); tasks then send an index.
    A worker ignores SIGINT: Ctrl-C (to the process group or to the parent) is the parent's to handle, which
    terminates every worker at once (`_run_pool`) instead of each dying in its own traceback."""
    import torch

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    torch.set_num_threads(threads)
    _worker_tasks[:] = tasks


def _run(index: int) -> tuple[int, dict[str, Any]]:
    cell, job, want, out = _worker_tasks[index]
    return index, run_cell(cell, job, want, out)


def execute(plan: CellPlan, job: Job, out: Path, workers: int = 1, say: Callable[[str], None] = print,
            scenes: dict[str, Path] | None = None, engine: str = "local",
            dask_address: str | None = None) -> list[dict[str, Any]]:
    """The records of every planned cell: read where finished with the same fingerprint, computed otherwise.

    A scene condition's cells read the store ``scenes`` gives for it (same sequences, another world).
    ``engine="dask"`` computes them on the Dask cluster at ``dask_address``, else on a LocalCluster of
    ``workers`` processes."""
    if workers < 1:
        raise ConfigError(f"--workers must be at least 1, got {workers}")
    check_engine(engine, dask_address)
    scenes = scenes or {}
    identities = {Path(job.store): store_identity(job.store, job.sequences)}
    records: list[dict[str, Any] | None] = [None] * len(plan.cells)
    todo = []
    total, kept = len(plan.cells), 0
    for i, cell in enumerate(plan.cells):
        store = scenes.get(cell.condition, Path(job.store))
        if store not in identities:
            identities[store] = store_identity(store, job.sequences)
        cjob = Job(**{**job.__dict__, "condition": cell.condition, "severity": cell.severity, "store": store,
                      "condition_seed": cell.condition_seed})
        want = fingerprint(cell, cjob, identities[store])
        done = read_cell(cell.path(out), want)
        if done is not None:
            records[i] = done
            kept += 1
            say(f"[{kept}/{total}] {cell.name}: finished earlier, kept ({_brief(done)})")
        else:
            todo.append((cell, cjob, want, out))
    count = kept

    def report(k: int, rec: dict[str, Any]) -> None:
        nonlocal count
        count += 1
        say(f"[{count}/{total}] {todo[k][0].name}: {_brief(rec)}, {rec['seconds']:.1f} s")

    n = min(workers, usable_cpus(), len(todo))
    index_of = {id(c): i for i, c in enumerate(plan.cells)}
    if engine == "dask" and todo:
        from admbench.benchmark.dask_cells import run_cells_dask

        threads = None if dask_address else max(1, usable_cpus() // max(n, 1))
        for k, rec in run_cells_dask(todo, max(n, 1), dask_address, threads, say):
            records[index_of[id(todo[k][0])]] = rec
            report(k, rec)
    elif n <= 1:
        for k, task in enumerate(todo):
            rec = run_cell(*task)
            records[index_of[id(task[0])]] = rec
            report(k, rec)
    else:
        for k, rec in _run_pool(todo, n, out):
            records[index_of[id(todo[k][0])]] = rec
            report(k, rec)
    if any(r is None for r in records):
        raise AdmbenchError("a cell finished without a record")
    return records   # type: ignore[return-value]


def _run_pool(todo: list[tuple], n: int, out: Path):
    """(index, record) of every task as it finishes, on ``n`` forked workers. Interrupted (Ctrl-C, or any error
    here), every worker is terminated at once: the finished cells are on disk (each written atomically), a cell in
    flight leaves only its scratch folder, which is removed; the same command then computes the rest."""
    ctx = multiprocessing.get_context("fork")   # the initializer's arguments are inherited, not pickled
    pool = ctx.Pool(n, initializer=_init_worker, initargs=(max(1, usable_cpus() // n), todo))
    try:
        yield from pool.imap_unordered(_run, range(len(todo)))
    except BaseException:
        pool.terminate()
        pool.join()
        remove_killed_cells_leftovers(out)
        raise
    pool.close()
    pool.join()


def _brief(rec: dict[str, Any]) -> str:
    p = rec["metrics"]["pooled"]
    t = "n/a" if p["t_rel_percent"] is None else f"{p['t_rel_percent']:.2f} %"
    a = "n/a" if p["ate_aligned_m"] is None else f"{p['ate_aligned_m']:.3f} m"
    return f"t_rel {t}, ATE* {a}"
