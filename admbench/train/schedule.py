"""Learning-rate schedules updated every optimiser step: linear warm-up, then constant, cosine or step decay.

The lr at step s is a pure function of s (and the config), so a resumed run that restores the scheduler's
step count continues the same curve exactly. The cosine horizon is `train.epochs`.
"""

from __future__ import annotations

import math

import torch

from admbench.train.config import TrainConfig


def lr_factor(step: int, cfg: TrainConfig, steps_per_epoch: int) -> float:
    """Multiplier of the base lr at optimiser step ``step`` (0-based)."""
    warm = int(round(cfg.warmup_epochs * steps_per_epoch))
    if step < warm:
        return (step + 1) / warm
    if cfg.schedule == "constant":
        return 1.0
    if cfg.schedule == "step":
        return cfg.step_gamma ** math.floor(step / max(1, round(cfg.step_epochs * steps_per_epoch)))
    total = cfg.epochs * steps_per_epoch
    progress = min(1.0, (step - warm) / max(1, total - warm))
    floor = cfg.min_lr / cfg.lr if cfg.lr else 0.0
    return floor + (1.0 - floor) * 0.5 * (1.0 + math.cos(math.pi * progress))


def make_scheduler(optimizer: torch.optim.Optimizer, cfg: TrainConfig,
                   steps_per_epoch: int) -> torch.optim.lr_scheduler.LambdaLR:
    """A `LambdaLR` stepping once per optimiser step (its state_dict holds only the step count and lrs)."""
    return torch.optim.lr_scheduler.LambdaLR(optimizer, lambda s: lr_factor(s, cfg, steps_per_epoch))
