"""How many CPU cores this process may use: the one count that worker pools (preprocessing, the benchmark,
the synthetic generators) are sized by. Ground floor, and free of heavy imports, so a worker start pays
nothing for it."""

from __future__ import annotations

import os


def usable_cpus() -> int:
    """The CPU cores this process may run on (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1
