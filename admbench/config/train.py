"""The `train:` section, typed: a typo is an error naming the key, not a silent default.

Every field is read by the trainer; a run's resolved section is saved with its checkpoints.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, ClassVar

from admbench.config.checks import MappingSection, check_choices
from admbench.config.fields import fields_of, setting
from admbench.errors import ConfigError

OPTIMIZERS = ("adamw", "sgd")
#: Precision name -> the torch dtype name autocast uses (fp32: no autocast); `train.precision` takes these.
PRECISION_DTYPES = {"fp32": None, "bf16": "bfloat16", "fp16": "float16"}
PRECISIONS = tuple(PRECISION_DTYPES)
SCHEDULES = ("constant", "cosine", "step")
LOGGERS = ("tensorboard", "none")
#: Seconds per unit of a `train.checkpoint_every` time ("30s", "10m", "1h").
TIME_UNITS = {"s": 1.0, "m": 60.0, "h": 3600.0}
_TIME = re.compile(r"^\s*(\d+(?:\.\d*)?|\.\d+)\s*([smh])\s*$")


@dataclass
class TrainConfig(MappingSection):
    """Optimisation, data loading, device and bookkeeping of a training run."""

    SECTION: ClassVar[str] = "train"

    optimizer: str = setting("adamw", "adamw (the paper's) or sgd (with momentum)", choices=OPTIMIZERS)
    lr: float = setting(1e-3, "Learning rate (the paper's 1e-3).")
    momentum: float = setting(0.9, "SGD momentum (sgd only).")
    weight_decay: float = setting(0.01, "AdamW / SGD weight decay.")
    batch_size: int = setting(4, "Global batch (split over DDP processes).", low=1, high=65536)
    window: int = setting(10, "Steps T per window (T+1 frames).", low=1, high=10**4)
    stride: int = setting(1, "Frames between window starts.", low=1, high=10**6)
    epochs: int = setting(50, "Number of epochs.", low=0, high=10**6)
    grad_clip: float | None = setting(None, "Max gradient norm; null = off.")
    seed: int = setting(0, "Model init, sample order and augmentation.", low=0, high=2**32 - 1)
    num_workers: int = setting(0, "DataLoader worker processes (persistent, with prefetch).", low=0, high=256)
    prefetch_factor: int = setting(2, "Batches each loader worker keeps ready (with num_workers > 0).")
    cache_mb: int = setting(2048, "Store arrays kept in memory after their first read, per dataset and loader "
                            "process (0: read from disk).", low=0, high=10**7)
    device: str = setting("auto", "auto (cuda when available, else cpu; admbench.device.auto_device), cpu, cuda, "
                          "cuda:N")
    precision: str = setting("fp32", "fp32 | bf16 | fp16 (autocast; fp16 with a gradient scaler)",
                             choices=PRECISIONS)
    compile: bool = setting(False, "torch.compile the model for training.")
    schedule: str = setting("constant", "constant | cosine | step, updated every optimiser step", choices=SCHEDULES)
    warmup_epochs: float = setting(0.0, "Linear warm-up from 0 to lr over this many epochs.")
    min_lr: float = setting(0.0, "cosine: the lr reached at the last step.")
    step_epochs: float = setting(10.0, "step: multiply the lr by step_gamma every step_epochs epochs.")
    step_gamma: float = setting(0.1, "step: the lr factor.")
    val_fraction: float = setting(0.1, "Held-in validation (no --val-sequences, no --val-store): the last fraction "
                                  "of the frames of every training sequence, never trained on.")
    best_metric: str = setting("auto", "auto (val/t_rel_percent, else val/ate_raw_m) or a metrics.jsonl key; "
                               "lower is better")
    keep_last: int | None = setting(None, "Newest epoch checkpoints kept (plus best and latest); null = all.")
    logger: str = setting("tensorboard", "tensorboard (RUN/tensorboard/) | none", choices=LOGGERS)
    checkpoint_every: Any = setting(None, "Also checkpoint part way through an epoch (RUN/checkpoints/mid_epoch.pt, "
                                    "resumed exactly): every N optimiser steps (an integer) or every stretch of "
                                    "training time ('30s', '10m', '1h'); null = at epoch ends only")

    def __post_init__(self) -> None:
        check_choices(self, "train")
        fields = fields_of(TrainConfig)
        for key in ("batch_size", "window", "stride", "epochs"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"train.{key}: {value!r} must be a positive integer")
            high = fields[key].metadata["high"]
            if value > high:
                raise ConfigError(f"train.{key}: {value!r} must be between 1 and {high}"
                                  + (" (also --epochs)" if key == "epochs" else ""))
        if not isinstance(self.num_workers, int) or self.num_workers < 0:
            raise ConfigError(f"train.num_workers: {self.num_workers!r} must be an integer >= 0")
        if not isinstance(self.prefetch_factor, int) or self.prefetch_factor < 1:
            raise ConfigError(f"train.prefetch_factor: {self.prefetch_factor!r} must be a positive integer")
        if self.keep_last is not None and (not isinstance(self.keep_last, int) or self.keep_last < 1):
            raise ConfigError(f"train.keep_last: {self.keep_last!r} must be a positive integer or null (keep all)")
        for key in ("lr", "weight_decay", "warmup_epochs", "min_lr", "momentum"):
            value = getattr(self, key)
            if not isinstance(value, (int, float)) or isinstance(value, bool) or value < 0:
                raise ConfigError(f"train.{key}: {value!r} must be a number >= 0")
        if isinstance(self.val_fraction, bool) or not isinstance(self.val_fraction, (int, float)) \
                or not 0 < self.val_fraction < 1:
            raise ConfigError(f"train.val_fraction: {self.val_fraction!r} must be a number in (0, 1)")
        if self.step_epochs <= 0 or not 0 < self.step_gamma <= 1:
            raise ConfigError("train.step_epochs must be > 0 and train.step_gamma in (0, 1]")
        checkpoint_interval(self.checkpoint_every)   # refused by name here, not when the first epoch is under way
        self.device = str(self.device)


def checkpoint_interval(value: Any) -> tuple[str, float] | None:
    """`train.checkpoint_every` as ("steps", N) or ("seconds", S); None when it is null (off)."""
    if value is None:
        return None
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise ConfigError(f"train.checkpoint_every: {value!r} must be a positive number of steps, a time such as "
                              "'30s', '10m' or '1h', or null (off)")
        return "steps", float(value)
    if isinstance(value, str):
        text = value.strip()
        if text.isascii() and text.isdigit() and int(text) >= 1:
            return "steps", float(int(text))
        match = _TIME.match(text)
        if match and float(match.group(1)) > 0:
            return "seconds", float(match.group(1)) * TIME_UNITS[match.group(2)]
    raise ConfigError(f"train.checkpoint_every: {value!r} is not a number of steps (e.g. 200) or a time (e.g. '30s', "
                      "'10m', '1h'); null turns it off")
