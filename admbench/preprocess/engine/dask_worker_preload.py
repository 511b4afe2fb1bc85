"""Preload of the LocalCluster's worker processes: they ignore SIGINT.

Ctrl-C in a terminal reaches the whole process group. A Dask worker that takes it dies in its own
asyncio CancelledError traceback while the parent is already stopping the run; ignoring it leaves
the interrupt to the parent, which cancels the tasks and closes the cluster (as the forked workers
of the local engines do, `runner._init_worker`).
"""

from __future__ import annotations

import signal


def dask_setup(worker) -> None:  # noqa: ARG001 - Dask's preload hook signature
    """Run by Dask in each worker process's main thread before it takes tasks."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
