"""DistributedDataParallel set-up from torchrun's environment (RANK, WORLD_SIZE, MASTER_ADDR...).

`torchrun --nproc_per_node N -m admbench.cli.main train ...` (or `--nnodes` for several machines)
runs one process per GPU (NCCL) or per CPU worker (gloo); without torchrun nothing happens.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from typing import Iterator

import torch
import torch.distributed as dist


@contextmanager
def distributed_from_env(backend: str | None = None) -> Iterator[tuple[int, int]]:
    """Yield (rank, world_size); initialises and tears down the process group under torchrun."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1 or (dist.is_available() and dist.is_initialized()):
        yield (dist.get_rank(), dist.get_world_size()) if dist.is_initialized() else (0, 1)
        return
    backend = backend or ("nccl" if torch.cuda.is_available() else "gloo")
    dist.init_process_group(backend=backend)
    if backend == "nccl":
        torch.cuda.set_device(int(os.environ.get("LOCAL_RANK", "0")))
    try:
        yield dist.get_rank(), dist.get_world_size()
    finally:
        dist.destroy_process_group()
