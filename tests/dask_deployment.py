"""A Dask deployment as users run one: `dask scheduler` and `dask worker` processes on 127.0.0.1.

Not a LocalCluster: the scheduler and the workers are separate programs started from the command
line, joined through a scheduler file, so admbench reaches them only by address (`--dask-address`).
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _dask_program() -> list[str]:
    exe = Path(sys.executable).with_name("dask")
    return [str(exe)] if exe.is_file() else [sys.executable, "-m", "dask"]


@contextlib.contextmanager
def dask_deployment(workers: int = 2, timeout: float = 60.0) -> Iterator[str]:
    """Start a scheduler and ``workers`` one-thread worker processes; yield the scheduler's address."""
    from distributed import Client

    folder = Path(tempfile.mkdtemp(prefix="admbench-dask-"))
    info = folder / "scheduler.json"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    dask = _dask_program()
    procs = [subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(info)], env=env, cwd=folder,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + timeout
        while not info.is_file():
            if time.monotonic() > deadline or procs[0].poll() is not None:
                raise RuntimeError("dask scheduler did not start")
            time.sleep(0.05)
        time.sleep(0.05)   # the file is written whole, but give its writer a moment
        address = json.loads(info.read_text())["address"]
        for _ in range(workers):
            procs.append(subprocess.Popen([*dask, "worker", address, "--nthreads", "1", "--no-dashboard",
                                           "--local-directory", str(folder)], env=env, cwd=folder,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        with Client(address, timeout=f"{timeout}s") as client:
            client.wait_for_workers(workers, timeout=timeout)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        shutil.rmtree(folder, ignore_errors=True)
