"""Where blocks run: processes on this machine (`local`) or a Dask cluster (`dask`).

Both take the same tasks — (plan index, start, stop) of one shard-aligned block — run
`blocks.run_block` on them and yield the records as blocks finish, in any order. The store
bytes do not depend on the engine or the number of workers. Dask reruns the task of a worker
that dies; the parent journals only finished blocks, so nothing is counted twice.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
from pathlib import Path
from typing import Any, Callable, Iterator

from admbench.errors import AdmbenchError
from admbench.preprocess.blocks import Plan, run_block
from admbench.preprocess.worker_setup import keep_large_blocks

ENGINES = ("local", "dask")
Task = tuple[int, int, int]

# Worker state of the local engine, inherited through fork (sources need not be picklable there).
_STATE: dict[str, Any] = {}


def usable_cpus() -> int:
    """The CPU cores this process may run on (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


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


def _quiet_worker() -> None:
    """Pool worker start-up: Ctrl-C (SIGINT to the whole process group) is the parent's to handle.

    The parent stops the pool and reports the interruption once; without this, every worker would print
    its own KeyboardInterrupt traceback. The worker also keeps large allocations for reuse (worker_setup).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    keep_large_blocks()


def _local_task(task: Task) -> dict[str, Any]:
    si, start, stop = task
    return run_block(_STATE["plans"][si], _STATE["store"], start, stop, _STATE["params"], _STATE["on_error"])


def run_local(plans: list[Plan], store: Path, tasks: list[Task], params: dict[str, Any], on_error: str,
              workers: int) -> Iterator[dict[str, Any]]:
    """Blocks in this process (workers=1) or in `workers` forked processes."""
    _STATE.update(plans=plans, store=str(store), params=params, on_error=on_error)
    try:
        if workers <= 1 or len(tasks) <= 1:
            keep_large_blocks()   # this process is the worker
            for task in tasks:
                yield _local_task(task)
            return
        import cv2

        threads = cv2.getNumThreads()
        cv2.setNumThreads(1)  # before fork: OpenCV's thread pool does not survive fork (children would hang)
        try:
            with mp.get_context("fork").Pool(min(workers, len(tasks)), initializer=_quiet_worker) as pool:
                yield from pool.imap_unordered(_local_task, tasks, chunksize=1)
        finally:
            cv2.setNumThreads(threads)
    finally:
        _STATE.clear()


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


def run_dask(plans: list[Plan], store: Path, tasks: list[Task], params: dict[str, Any], on_error: str,
             workers: int, address: str | None = None,
             echo: Callable[[str], None] = print) -> Iterator[dict[str, Any]]:
    """Blocks as tasks of a Dask cluster: the one at `address`, else a LocalCluster of `workers` processes.

    Workers on other machines must see the raw data and the store at the same paths (a shared
    filesystem); each writes its blocks' shard files there.
    """
    from concurrent.futures import CancelledError

    from distributed import KilledWorker, as_completed

    client, cluster = _dask_client(address, workers, echo)
    futures: list = []
    try:
        shared = [client.scatter(p, broadcast=True, hash=False) for p in plans]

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
                # then forgets the block's task. Scatter the plan again and resubmit the block (3 times at most).
                si, start, stop, tries = block_of[fut.key]
                if tries >= 3:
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
        client.close()
        if cluster is not None:
            cluster.close()
