"""What a training run is asked to do, beside its config: `run_training(sections, request)`.

The config (`admbench.config.Sections`) says what is trained; the request says on which stores, into which run
folder, and how the run is started (new, resumed, overwritten, initialised from a checkpoint), as the command line
or a library caller names it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import torch


@dataclass(frozen=True)
class TrainingRequest:
    """A training run's folder, data and start, beside its config.

    ``epochs`` / ``device`` are ``--epochs`` / ``--device``: they override ``train.epochs`` / ``train.device``
    (`overrides`); ``resolved_device`` is where ``device`` (else ``train.device``) runs, when the caller has
    already resolved it (the command line, for the process group), else resolved by `run_training`, once.
    ``changes`` (dotted key -> value, what the user named) are what a ``resume`` may change
    (`admbench.train.resume_changes`). ``config_name`` (the bundled name or file the config came from) is written
    into a new run's marker, for `admbench runs`.
    """

    run_dir: Path
    stores: Sequence[Path]
    val_stores: Sequence[Path] = ()
    train_sequences: Sequence[str] | None = None
    val_sequences: Sequence[str] | None = None
    resume: bool = False
    overwrite: bool = False
    init_from: Path | None = None
    epochs: int | None = None
    device: str | None = None
    resolved_device: torch.device | None = None
    progress: bool = True
    on_epoch: Callable[[dict[str, Any]], None] | None = None
    changes: Mapping[str, Any] | None = None
    config_name: str | None = None

    def overrides(self) -> dict[str, Any]:
        """``--epochs`` / ``--device`` as the config keys they set (``train.epochs``, ``train.device``)."""
        return {**({"train.epochs": int(self.epochs)} if self.epochs is not None else {}),
                **({"train.device": str(self.device)} if self.device is not None else {})}
