"""The `dask` engine: blocks as tasks of a Dask cluster, the one at an address or a LocalCluster.

A LocalCluster takes seconds to start (a scheduler, a nanny and a worker process per worker, each
importing distributed, then admbench on its first task). Those seconds are not waited out: this
process runs blocks itself, one after another, until the cluster is up, then hands the remaining
blocks to it. Blocks are independent and written where they are computed, so the store's bytes
do not depend on who ran which block.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Callable, Iterator

from admbench.errors import AdmbenchError
from admbench.preprocess.blocks import Plan, run_block
from admbench.preprocess.worker_setup import keep_large_blocks

Task = tuple[int, int, int]
RESUBMITS = 3   #: times a block lost with its workers is submitted again


def _dask_client(address: str | None, workers: int, echo: Callable[[str], None]):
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
                           silence_logs=40)
    client = Client(cluster)
    link = client.dashboard_link if dashboard else "none (install bokeh for the dashboard)"
    echo(f"dask: local cluster of {workers} worker process(es), scheduler {cluster.scheduler_address}, "
         f"dashboard {link}")
    return client, cluster


def _close(client, cluster) -> None:
    client.close()
    if cluster is not None:
        cluster.close()


def run_dask(plans: list[Plan], store: Path, tasks: list[Task], params: dict[str, Any], on_error: str,
             workers: int, address: str | None = None,
             echo: Callable[[str], None] = print) -> Iterator[dict[str, Any]]:
    """Blocks as tasks of a Dask cluster: the one at `address`, else a LocalCluster of `workers` processes
    (started in the background while this process runs the first blocks).

    Workers on other machines must see the raw data and the store at the same paths (a shared
    filesystem); each writes its blocks' shard files there.
    """
    remaining = list(tasks)
    if address:
        client, cluster = _dask_client(address, workers, echo)
    else:
        client, cluster, here = yield from _while_starting(plans, store, remaining, params, on_error, workers, echo)
        if here:
            echo(f"dask: {here} block(s) ran in a local process while the cluster started")
    try:
        yield from _on_cluster(client, plans, store, remaining, params, on_error, echo)
    finally:
        _close(client, cluster)


def _while_starting(plans: list[Plan], store: Path, remaining: list[Task], params: dict[str, Any], on_error: str,
                    workers: int, echo: Callable[[str], None]):
    """Start a LocalCluster in the background; meanwhile run blocks from the front of ``remaining`` (popped)
    in one forked process, one at a time, and yield their records. Returns (client, cluster, blocks run).

    The process is forked before the cluster's threads exist (forking beside a running event loop is not
    safe), and the blocks run there rather than here so that this process's start-up of the cluster does
    not wait on them for the interpreter lock.
    """
    import multiprocessing as mp

    import cv2

    here = 0
    if not remaining:
        return (*_dask_client(None, workers, echo), here)
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)  # before fork: OpenCV's thread pool does not survive fork
    _FORKED.update(plans=plans, store=str(Path(store).resolve()), params=params, on_error=on_error)
    try:
        pool = mp.get_context("fork").Pool(1, initializer=_quiet_worker)   # inherits _FORKED (plans need not pickle)
    finally:
        cv2.setNumThreads(threads)
        _FORKED.clear()
    with pool, ThreadPoolExecutor(1, thread_name_prefix="dask-start") as starter:
        starting = starter.submit(_dask_client, None, workers, echo)
        try:
            while remaining and not starting.done():
                record = pool.apply_async(_forked_block, (remaining[0],)).get()
                remaining.pop(0)
                here += 1
                yield record
        except BaseException:
            _close(*starting.result())
            raise
        return (*starting.result(), here)


_FORKED: dict[str, Any] = {}


def _forked_block(task: Task) -> dict[str, Any]:
    si, start, stop = task
    return run_block(_FORKED["plans"][si], _FORKED["store"], start, stop, _FORKED["params"], _FORKED["on_error"])


def _quiet_worker() -> None:
    """Ctrl-C (SIGINT to the whole process group) is the parent's to handle; large blocks kept for reuse."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    keep_large_blocks()


def _on_cluster(client, plans: list[Plan], store: Path, tasks: list[Task], params: dict[str, Any], on_error: str,
                echo: Callable[[str], None]) -> Iterator[dict[str, Any]]:
    """Submit every task, yield records as they finish; resubmit a block the scheduler forgot."""
    from concurrent.futures import CancelledError

    from distributed import KilledWorker, as_completed

    if not tasks:
        return
    futures: list = []
    try:
        used = sorted({si for si, _, _ in tasks})
        shared = {si: client.scatter(plans[si], broadcast=True, hash=False) for si in used}

        def submit(si: int, start: int, stop: int):
            fut = client.submit(run_block, shared[si], str(Path(store).resolve()), start, stop, params, on_error,
                                True, pure=False)
            futures.append(fut)
            return fut

        block_of = {}
        for si, start, stop in tasks:
            block_of[submit(si, start, stop).key] = (si, start, stop, 0)
        pending = as_completed(list(futures))
        for fut in pending:
            try:
                result = fut.result()
            except CancelledError:
                # A killed worker can take the last copy of a block's scattered plan with it; the scheduler
                # then forgets the block's task. Scatter the plan again and resubmit the block.
                si, start, stop, tries = block_of[fut.key]
                if tries >= RESUBMITS:
                    raise AdmbenchError(f"dask: the block of frames {start}-{stop - 1} was lost with its workers "
                                        f"{tries + 1} times; see the worker logs") from None
                shared[si] = client.scatter(plans[si], broadcast=True, hash=False)
                again = submit(si, start, stop)
                block_of[again.key] = (si, start, stop, tries + 1)
                pending.add(again)
                echo(f"dask: the block of frames {start}-{stop - 1} was lost with a worker; resubmitted")
                continue
            except KilledWorker as exc:
                raise AdmbenchError(f"dask: a block task killed its workers repeatedly ({exc}); "
                                    "see the worker logs") from None
            yield result
            fut.release()
    finally:
        for fut in futures:
            fut.cancel()
