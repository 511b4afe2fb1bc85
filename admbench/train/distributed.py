"""DistributedDataParallel set-up from torchrun's environment (RANK, WORLD_SIZE, MASTER_ADDR...).

`torchrun --nproc_per_node N -m admbench.cli.main train ...` (or `--nnodes` for several machines)
runs one process per GPU (NCCL) or per CPU worker (gloo); without torchrun nothing happens. Several
machines: `torchrun --nnodes 2 --node_rank R --nproc_per_node 8 --rdzv_backend c10d --rdzv_endpoint HOST:29500`.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager

import torch
import torch.distributed as dist

from admbench.device import auto_device

log = logging.getLogger(__name__)


@contextmanager
def distributed_from_env(device: torch.device | str | None = None,
                         backend: str | None = None) -> Iterator[tuple[int, int]]:
    """Yield (rank, world_size); initialises and tears down the process group under torchrun.

    The backend follows the training device: NCCL for CUDA (each rank on `cuda:LOCAL_RANK`), gloo for CPU.
    """
    world = int(os.environ.get("WORLD_SIZE", "1"))
    launched = world > 1 or "TORCHELASTIC_RUN_ID" in os.environ  # torchrun, also with one process
    if not launched or (dist.is_available() and dist.is_initialized()):
        yield (dist.get_rank(), dist.get_world_size()) if dist.is_initialized() else (0, 1)
        return
    if device is None:
        device = auto_device()
    backend = backend or ("nccl" if torch.device(device).type == "cuda" else "gloo")
    dist.init_process_group(backend=backend)
    if backend == "nccl":
        torch.cuda.set_device(int(os.environ.get("LOCAL_RANK", "0")))
    log.info("process group %s: rank %d of %d", backend, dist.get_rank(), dist.get_world_size())
    try:
        yield dist.get_rank(), dist.get_world_size()
    finally:
        dist.destroy_process_group()
