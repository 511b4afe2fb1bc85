"""Blocks in forked worker processes, for the local engine and for the Dask engine while its cluster starts.

The plans reach the children by inheritance through fork (a reader's source need not pickle). OpenCV's
thread pool does not survive fork, so the parent runs one OpenCV thread while it forks; each child
ignores Ctrl-C (the parent stops the pool and reports the interruption once) and keeps large
allocations for reuse (`worker_setup`).
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import signal
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from admbench.preprocess.engine.blocks import Plan, run_block
from admbench.preprocess.engine.worker_setup import keep_large_blocks

Task = tuple[int, int, int]
_STATE: dict[str, Any] = {}


def run_task(task: Task) -> dict[str, Any]:
    """One (plan index, start, stop) block of the plans the pool was forked with."""
    si, start, stop = task
    return run_block(_STATE["plans"][si], _STATE["store"], start, stop, _STATE["params"], _STATE["on_error"])


def _quiet_worker() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    keep_large_blocks()


@contextlib.contextmanager
def forked_pool(plans: list[Plan], store: Path | str, params: dict[str, Any], on_error: str,
                workers: int) -> Iterator[mp.pool.Pool]:
    """A fork pool of ``workers`` processes whose `run_task` sees ``plans``; terminated on exit."""
    import cv2

    _STATE.update(plans=plans, store=str(Path(store).resolve()), params=params, on_error=on_error)
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        with mp.get_context("fork").Pool(workers, initializer=_quiet_worker) as pool:
            cv2.setNumThreads(threads)
            yield pool
    finally:
        cv2.setNumThreads(threads)
        _STATE.clear()
