"""Preload of the LocalCluster's worker processes: they ignore SIGINT and keep their logs to CRITICAL.

Ctrl-C in a terminal reaches the whole process group. A Dask worker that takes it dies in its own
asyncio CancelledError traceback while the parent is already stopping the run; ignoring it leaves
the interrupt to the parent, which cancels the tasks and closes the cluster (as the forked workers
of the local engines do, `runner._init_worker`). While the cluster closes, a worker whose heartbeat
finds the scheduler gone logs an ERROR traceback; a task's own failure reaches the parent as its
exception, so a worker's ERROR lines would only repeat that or describe the teardown.
"""

from __future__ import annotations

import logging
import signal


def dask_setup(worker) -> None:  # noqa: ARG001 - Dask's preload hook signature
    """Run by Dask in each worker process's main thread before it takes tasks."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in ("distributed", "tornado"):
        for handler in logging.getLogger(name).handlers:
            if isinstance(handler, logging.StreamHandler):
                handler.setLevel(logging.CRITICAL)
    logging.getLogger("asyncio").setLevel(logging.CRITICAL)
