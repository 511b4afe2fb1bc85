"""The `dask` engine: blocks as tasks of a Dask cluster, the one at an address or a LocalCluster.

A LocalCluster takes seconds to start (a scheduler, a nanny and a worker process per worker, each
importing distributed, then admbench on its first task). Those seconds are not waited out: as many
local processes as workers run blocks until the cluster is up; then the cluster takes the rest.
Blocks are independent and written where they are computed, so the store's bytes
do not depend on who ran which block.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from admbench.errors import AdmbenchError
from admbench.preprocess.engine.blocks import Plan, run_block
from admbench.preprocess.engine.forked_blocks import Task, forked_pool, run_task

RESUBMITS = 3   #: times a block lost with its workers is submitted again
WORKER_PRELOAD = "admbench.preprocess.engine.dask_worker_preload"   #: a local worker ignores Ctrl-C (the parent's)


def dask_client(address: str | None, workers: int, echo: Callable[[str], None]):
    """(client, cluster): a client of the scheduler at ``address`` (cluster None), else of a new LocalCluster of
    ``workers`` single-threaded processes. Used by preprocessing and by the benchmark's cells."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise AdmbenchError("--engine dask needs the 'distributed' package (pip install 'dask[distributed]')") from None
    if address:
        try:
            client = Client(address, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise AdmbenchError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        echo(f"dask: joined {address} ({len(client.scheduler_info()['workers'])} workers)")
        return client, None
    import importlib.util

    dashboard = ":0" if importlib.util.find_spec("bokeh") else None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=dashboard,
                           silence_logs=40, preload=[WORKER_PRELOAD])
    client = Client(cluster)
    link = client.dashboard_link if dashboard else "none (install bokeh for the dashboard)"
    echo(f"dask: local cluster of {workers} worker process(es), scheduler {cluster.scheduler_address}, "
         f"dashboard {link}")
    return client, cluster


def close_dask(client, cluster) -> None:
    """Close what `dask_client` opened (a cluster it started, too), with the teardown's log lines silenced: after
    Ctrl-C the scheduler (in this process) can log a CRITICAL traceback for a reply it can no longer send to the
    closed client, and asyncio one for a request it was serving when a worker left, neither of which says anything
    the run's own exit does not."""
    with _teardown_logs_silenced():
        client.close()
        if cluster is not None:
            cluster.close()


@contextlib.contextmanager
def _teardown_logs_silenced():
    """Silence the stream handlers Distributed puts on its ``distributed`` and ``tornado`` loggers (which its
    child loggers reach whatever their own levels) and the ``asyncio`` logger; restored after."""
    handlers = [h for name in ("distributed", "tornado") for h in logging.getLogger(name).handlers
                if isinstance(h, logging.StreamHandler)]
    aio = logging.getLogger("asyncio")
    levels, aio_level = [h.level for h in handlers], aio.level
    for h in handlers:
        h.setLevel(logging.CRITICAL + 1)
    aio.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for h, level in zip(handlers, levels):
            h.setLevel(level)
        aio.setLevel(aio_level)


def run_dask(plans: list[Plan], store: Path, tasks: list[Task], params: dict[str, Any], on_error: str,
             workers: int, address: str | None = None,
             echo: Callable[[str], None] = print) -> Iterator[dict[str, Any]]:
    """Blocks as tasks of a Dask cluster: the one at `address`, else a LocalCluster of `workers` processes
    (started in the background while `workers` local processes run the first blocks).

    Workers on other machines must see the raw data and the store at the same paths (a shared
    filesystem); each writes its blocks' shard files there.
    """
    if not address:
        yield from _local_cluster(plans, store, list(tasks), params, on_error, workers, echo)
        return
    client, cluster = dask_client(address, workers, echo)
    run = None
    try:
        run = _ClusterRun(client, plans, store, tasks, params, on_error, echo)
        yield from run.records()
    finally:
        if run is not None:
            run.cancel()
        close_dask(client, cluster)


def _local_cluster(plans: list[Plan], store: Path, remaining: list[Task], params: dict[str, Any], on_error: str,
                   workers: int, echo: Callable[[str], None]) -> Iterator[dict[str, Any]]:
    """Start a LocalCluster in the background; until it is up, run blocks from the front of ``remaining`` in
    ``workers`` forked processes; then the cluster takes the rest at once while the local blocks finish.

    The processes are forked before the cluster's threads exist (forking beside a running event loop is
    not safe), and the blocks run there rather than in this process so that this process's start-up of
    the cluster does not wait on them for the interpreter lock.
    """
    from collections import deque

    if not remaining:   # nothing to do: no cluster to start
        return
    in_flight: deque = deque()
    here = 0
    run = None
    # The pool is forked before the starter thread exists (items enter left to right).
    with forked_pool(plans, store, params, on_error, workers) as pool, \
            ThreadPoolExecutor(1, thread_name_prefix="dask-start") as starter:
        starting = starter.submit(dask_client, None, workers, echo)
        taken = False
        try:
            while remaining and not starting.done():
                while remaining and len(in_flight) < workers:
                    in_flight.append(pool.apply_async(run_task, (remaining.pop(0),)))
                in_flight[0].wait(0.05)
                while in_flight and in_flight[0].ready():
                    here += 1
                    yield in_flight.popleft().get()
            client, cluster = starting.result()
            taken = True
            try:
                if remaining:
                    run = _ClusterRun(client, plans, store, remaining, params, on_error, echo)
                while in_flight:
                    here += 1
                    yield in_flight.popleft().get()
                if here:
                    echo(f"dask: {here} block(s) ran in local processes while the cluster started")
                if run is not None:
                    yield from run.records()
            finally:
                if run is not None:
                    run.cancel()
                close_dask(client, cluster)
        finally:
            if not taken:   # a local block failed (or Ctrl-C) while the cluster was starting
                try:
                    close_dask(*starting.result())
                except Exception:  # noqa: BLE001 - the cluster failed to start too; the first error is raised
                    pass


class _ClusterRun:
    """Every task submitted at once; `records` yields them as they finish and resubmits a forgotten block."""

    def __init__(self, client, plans: list[Plan], store: Path, tasks: list[Task], params: dict[str, Any],
                 on_error: str, echo: Callable[[str], None]):
        self.client, self.plans, self.store, self.params, self.on_error = client, plans, str(Path(store).resolve()), \
            params, on_error
        self.echo = echo
        self.futures: list = []
        self.shared = {si: client.scatter(plans[si], broadcast=True, hash=False)
                       for si in sorted({t[0] for t in tasks})}
        self.block_of = {}
        for si, start, stop in tasks:
            self.block_of[self._submit(si, start, stop).key] = (si, start, stop, 0)

    def _submit(self, si: int, start: int, stop: int):
        fut = self.client.submit(run_block, self.shared[si], self.store, start, stop, self.params, self.on_error,
                                 True, pure=False)
        self.futures.append(fut)
        return fut

    def records(self) -> Iterator[dict[str, Any]]:
        from concurrent.futures import CancelledError

        from distributed import KilledWorker, as_completed

        pending = as_completed(list(self.futures))
        for fut in pending:
            try:
                result = fut.result()
            except CancelledError:
                # A killed worker can take the last copy of a block's scattered plan with it; the scheduler
                # then forgets the block's task. Scatter the plan again and resubmit the block.
                si, start, stop, tries = self.block_of[fut.key]
                if tries >= RESUBMITS:
                    raise AdmbenchError(f"dask: the block of frames {start}-{stop - 1} was lost with its workers "
                                        f"{tries + 1} times; see the worker logs") from None
                self.shared[si] = self.client.scatter(self.plans[si], broadcast=True, hash=False)
                again = self._submit(si, start, stop)
                self.block_of[again.key] = (si, start, stop, tries + 1)
                pending.add(again)
                self.echo(f"dask: the block of frames {start}-{stop - 1} was lost with a worker; resubmitted")
                continue
            except KilledWorker as exc:
                raise AdmbenchError(f"dask: a block task killed its workers repeatedly ({exc}); "
                                    "see the worker logs") from None
            yield result
            fut.release()

    def cancel(self) -> None:
        for fut in self.futures:
            fut.cancel()
