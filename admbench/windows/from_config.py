"""The dataset a config describes: windows of its `train:` length and stride over stores, for its model's sensors,
augmented as its `data:` section says (training) or not (validation, prediction)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from admbench.config.sections import Sections
from admbench.windows.dataset import HeldInSplit, WindowDataset


def make_dataset(sections: Sections, stores: Sequence[Path], sequences: Sequence[str] | None,
                 augment: bool, statistics: dict[str, Any] | None = None,
                 held_in: HeldInSplit | None = None) -> WindowDataset:
    """Windows of the config's length/stride over ``stores`` for the model's sensors (``held_in``: one part of
    every sequence, the training head or the validation tail)."""
    train_cfg, data_cfg = sections.train, sections.data
    return WindowDataset(stores, list(sections.model.sensors), window=train_cfg.window, stride=train_cfg.stride,
                         sequences=sequences, augment=data_cfg.augment if augment else None, seed=train_cfg.seed,
                         motion_frame=data_cfg.motion_frame, statistics=statistics, cache_mb=train_cfg.cache_mb,
                         held_in=held_in, scan_prior=sections.model.lidar_prior == "scan")
