"""The `train:` section of a config file, typed: a typo is an error naming the key, not a silent default.

Every field is read by the trainer; a run's resolved section is saved with its checkpoints.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

from admbench.errors import ConfigError

OPTIMIZERS = ("adamw", "sgd")
PRECISIONS = ("fp32", "bf16", "fp16")
SCHEDULES = ("constant", "cosine", "step")
LOGGERS = ("tensorboard", "none")


def train_defaults() -> dict[str, Any]:
    """Every `train:` key with its default, for config files that leave some out."""
    return {f.name: f.default for f in dataclasses.fields(TrainConfig)}


@dataclass
class TrainConfig:
    """Optimisation, data loading, device and bookkeeping of a training run."""

    optimizer: str = "adamw"  #: adamw | sgd
    lr: float = 1e-3
    momentum: float = 0.9  #: SGD only
    weight_decay: float = 0.01
    batch_size: int = 4  #: global batch (split over DDP processes)
    window: int = 10
    stride: int = 1
    epochs: int = 50
    grad_clip: float | None = None
    seed: int = 0
    num_workers: int = 0
    prefetch_factor: int = 2  #: batches each loader worker keeps ready (with num_workers > 0)
    cache_mb: int = 2048  #: store arrays kept in memory after their first read, per dataset and loader process
    device: str = "auto"  #: auto (cuda when available), cpu, cuda, cuda:N
    precision: str = "fp32"  #: fp32 | bf16 | fp16 (autocast; fp16 with a gradient scaler)
    compile: bool = False  #: torch.compile the model for training
    schedule: str = "constant"  #: constant | cosine | step, updated every optimiser step
    warmup_epochs: float = 0.0  #: linear warm-up from 0 to lr over this many epochs
    min_lr: float = 0.0  #: cosine: the lr reached at the last step
    step_epochs: float = 10.0  #: step: multiply the lr by step_gamma every step_epochs epochs
    step_gamma: float = 0.1
    best_metric: str = "auto"  #: auto (val/t_rel_percent, else val/ate_raw_m) or a metrics.jsonl key; lower is better
    keep_last: int | None = None  #: keep this many newest epoch checkpoints (plus best and latest); null = all
    logger: str = "tensorboard"  #: tensorboard (RUN/tensorboard/) | none

    def __post_init__(self) -> None:
        for key, allowed in (("optimizer", OPTIMIZERS), ("precision", PRECISIONS), ("schedule", SCHEDULES),
                             ("logger", LOGGERS)):
            if getattr(self, key) not in allowed:
                raise ConfigError(f"train.{key}: {getattr(self, key)!r} is not one of {', '.join(allowed)}")
        from admbench.config_types import INT_RANGES

        for key in ("batch_size", "window", "stride", "epochs"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"train.{key}: {value!r} must be a positive integer")
            high = INT_RANGES[f"train.{key}"][1]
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
        if self.step_epochs <= 0 or not 0 < self.step_gamma <= 1:
            raise ConfigError("train.step_epochs must be > 0 and train.step_gamma in (0, 1]")
        self.device = str(self.device)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | "TrainConfig" | None) -> "TrainConfig":
        """From a config's `train:` mapping; unknown keys are refused by name."""
        if isinstance(data, TrainConfig):
            return data
        if data is None:
            data = {}
        from admbench.config_types import dataclass_from_section

        return dataclass_from_section(cls, "train", data)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def config_differences(given: Mapping[str, Any], used: Mapping[str, Any], prefix: str = "") -> list[str]:
    """Dotted keys whose values differ between two configs, as `key (given X, run uses Y)`."""
    out = []
    for key in sorted(set(given) | set(used)):
        a, b = given.get(key), used.get(key)
        name = f"{prefix}{key}"
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            out += config_differences(a, b, name + ".")
        elif a != b:
            out.append(f"{name} (given {a!r}, run uses {b!r})")
    return out
