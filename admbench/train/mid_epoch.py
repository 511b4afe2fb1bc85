"""Checkpoints part way through an epoch (`train.checkpoint_every`, Ctrl-C) and their exact resume.

A mid-epoch checkpoint is an ordinary checkpoint (`save_checkpoint`: atomic, `latest` points at it) written to
`RUN/checkpoints/mid_epoch.pt` after a completed optimiser step. Its ``epoch`` is the epochs completed, as in an
epoch checkpoint, and ``extra["mid_epoch"]`` says how far into the next one it got: the batches done, the epoch's
running loss and router sums (so that the resumed epoch logs the same means), the samples seen and the seconds
spent. The RNG states are those after that step.

Why the resumed epoch is the same epoch: its sample order is a pure function of (``train.seed``, epoch) (the
`DistributedSampler`), so `ResumableSampler` reproduces it and drops the indices of the batches done; the
augmentation of a window is drawn from a generator seeded by (``train.seed``, epoch, window index)
(`WindowDataset._rng`), so skipping windows moves no other window's draws; and the global RNG states are set back
after the data loader's iterator is made (making one draws its base seed from torch's RNG, which the saved state
already holds), so everything after draws what it drew in the uninterrupted run.
"""

from __future__ import annotations

import itertools
import logging
import os
import signal
import threading
import time
from pathlib import Path
from typing import Any

import torch

from admbench.errors import AdmbenchError
from admbench.windows.dataset import EpochIndexSampler

log = logging.getLogger(__name__)

#: The file of a run's mid-epoch checkpoint (one, replaced atomically; removed once its epoch has its own).
MID_EPOCH = "mid_epoch.pt"


class ResumableSampler(EpochIndexSampler):
    """`EpochIndexSampler` that can start an epoch part way: ``start`` indices (of this process) are left out.

    With ``start`` 0 (every epoch but a resumed one) it yields exactly what `EpochIndexSampler` yields.
    """

    def __init__(self, sampler):
        super().__init__(sampler)
        self.start = 0

    def set_epoch(self, epoch: int) -> None:
        super().set_epoch(epoch)
        self.start = 0

    def __iter__(self):
        if not self.start:
            return super().__iter__()
        return ((self.epoch, int(i)) for i in itertools.islice(iter(self.sampler), self.start, None))


class CheckpointClock:
    """When `train.checkpoint_every` (("steps", N) or ("seconds", S), or None: never) asks for a checkpoint."""

    def __init__(self, interval: tuple[str, float] | None):
        self.kind, self.every = interval if interval is not None else (None, 0.0)
        self.last = time.monotonic()

    def reset(self) -> None:
        """A checkpoint was written (also an epoch's): the next one is a whole interval away."""
        self.last = time.monotonic()

    def due(self, step: int) -> bool:
        """Whether a checkpoint is due after global step ``step`` (steps completed)."""
        if self.kind == "steps":
            return step % int(self.every) == 0
        if self.kind == "seconds":
            return time.monotonic() - self.last >= self.every
        return False


class Interrupts:
    """Ctrl-C during training, deferred to the end of the step: the first one is noted (`requested`) and the
    trainer checkpoints and stops; a second one stops at once (the checkpoints on disk are left as they are).

    Only installed in the main thread over Python's own SIGINT handler, and only when ``enabled`` (one process:
    under DDP the processes could not agree on the step they stop after); otherwise Ctrl-C is what it was. Data
    loader workers forked meanwhile inherit the handler and ignore the Ctrl-C (the training process stops them);
    spawned ones stop on it, and the loader failure that follows is taken as the Ctrl-C (`batches_of`).
    """

    def __init__(self, enabled: bool = True):
        self.enabled, self.requested, self._previous, self._pid = enabled, False, None, os.getpid()

    def __enter__(self) -> Interrupts:
        if (self.enabled and threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
            self._pid = os.getpid()
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def _handle(self, signum, frame) -> None:
        if os.getpid() != self._pid:   # a forked data loader worker: the training process decides, it serves on
            return
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        log.warning("Ctrl-C: stopping after this step with a checkpoint (Ctrl-C again to stop at once, without it)")

    def __exit__(self, *exc: Any) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None


class LoaderStopped(Exception):
    """The data loader failed after a Ctrl-C was noted (its worker processes got the Ctrl-C too)."""


def batches_of(loader_iter, interrupts: Interrupts):
    """The loader's batches as they come; a loader failure after a noted Ctrl-C is `LoaderStopped` (the step
    before it was complete, so the trainer can still checkpoint there)."""
    while True:
        try:
            batch = next(loader_iter)
        except StopIteration:
            return
        except Exception as exc:
            if interrupts.requested:
                raise LoaderStopped(str(exc)) from exc
            raise
        yield batch


def tally_state(tally) -> dict[str, Any]:
    """The running sums of a `StepTally` (loss terms in float64, router weights), as CPU tensors."""
    return {"terms": {k: v.detach().cpu() for k, v in tally.terms.items()},
            "router": {k: v.detach().cpu() for k, v in tally.router.items()}}


def restore_tally(tally, state: dict[str, Any], device: torch.device) -> None:
    """Put saved sums back into a fresh `StepTally`: the next additions are the ones the uninterrupted run made."""
    tally.terms = {k: v.to(device) for k, v in state["terms"].items()}
    tally.router = {k: v.to(device) for k, v in state["router"].items()}


def check_position(ckpt: dict[str, Any], steps_per_epoch: int, world: int) -> dict[str, Any] | None:
    """The mid-epoch position a resumed checkpoint holds (None for an epoch checkpoint), checked against this
    run's epoch length and process count; one that cannot be continued exactly is an error saying why."""
    position = (ckpt.get("extra") or {}).get("mid_epoch")
    if not position:
        return None
    where = ckpt.get("path", "the checkpoint")
    if int(position.get("steps_per_epoch", -1)) != steps_per_epoch:
        raise AdmbenchError(f"{where}: was written part way through an epoch of {position.get('steps_per_epoch')} "
                            f"steps, this run's epoch has {steps_per_epoch} (other data or train.batch_size); resume "
                            "with the run's own stores, or resume an epoch checkpoint (--overwrite starts anew)")
    if len(position.get("ranks") or ()) != world:
        raise AdmbenchError(f"{where}: was written part way through an epoch by {len(position.get('ranks') or ())} "
                            f"process(es), this run has {world}; resume it with as many")
    return position


def describe(path: Path, epoch: int, done: int, steps: int) -> str:
    """`checkpoints/mid_epoch.pt (epoch 3, 12 of 40 steps)`."""
    return f"{path} (epoch {epoch + 1}, {done} of {steps} steps)"
