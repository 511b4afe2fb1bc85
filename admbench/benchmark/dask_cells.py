"""The benchmark's cells as tasks of a Dask cluster (`--engine dask`): the preprocessing's cluster, reused.

A cell is independent of every other: its task predicts, scores and writes its own cell file (atomically)
and returns the record, so cells may run on any worker in any order and an interrupted run keeps what
finished. Workers on other machines must see the stores, the runs and OUT at the same paths.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any


def _cell_task(cell, job, want, out, torch_threads: int | None) -> dict[str, Any]:
    """One cell in a Dask worker: this worker's share of the threads, then `run_cell`."""
    from admbench.benchmark.cells import run_cell
    from admbench.preprocess.engine.worker_setup import frame_worker

    frame_worker()                   # one OpenCV thread, large blocks kept (the condition ops are numpy/OpenCV)
    if torch_threads:
        import torch

        torch.set_num_threads(torch_threads)
    return run_cell(cell, job, want, out)


def run_cells_dask(todo: list[tuple], workers: int, address: str | None, torch_threads: int | None,
                   say: Callable[[str], None]) -> Iterator[tuple[int, dict[str, Any]]]:
    """(index into ``todo``, record) as cells finish on the cluster at ``address``, else on a LocalCluster of
    ``workers`` processes; unfinished cells are cancelled and a started cluster closed on the way out (a remote
    cluster's workers may still be finishing a cancelled cell: its scratch is theirs, left alone)."""
    from distributed import as_completed

    from admbench.preprocess.engine.dask_cluster import close_dask, dask_client

    client, cluster = dask_client(address, workers, say)
    futures = []
    try:
        index = {}
        for k, task in enumerate(todo):
            fut = client.submit(_cell_task, *task, torch_threads, pure=False)
            index[fut.key] = k
            futures.append(fut)
        for fut in as_completed(futures):
            yield index[fut.key], fut.result()
            fut.release()
    finally:
        for fut in futures:
            fut.cancel()
        close_dask(client, cluster)
        if cluster is not None and todo:   # our own workers are gone: a cell they were computing left scratch
            from admbench.benchmark.cells import remove_killed_cells_leftovers

            remove_killed_cells_leftovers(todo[0][3])
