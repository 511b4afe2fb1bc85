"""TensorBoard event files under `RUN/tensorboard/` (`train.logger: tensorboard`), written by rank 0 only.

Scalars use the epoch as their step, images the epoch too; a resumed run purges events after its resume
point so the curves show the run that the checkpoints hold. `metrics.jsonl` stays the source of truth.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np


class RunLogger:
    """Epoch scalars and images for TensorBoard; a no-op when disabled."""

    def __init__(self, run_dir: Path, enabled: bool, resume_epoch: int = 0):
        self.writer = None
        if enabled:
            from torch.utils.tensorboard import SummaryWriter

            self.writer = SummaryWriter(str(Path(run_dir) / "tensorboard"),
                                        purge_step=resume_epoch + 1 if resume_epoch else None)

    def epoch(self, record: dict[str, Any], images: dict[str, np.ndarray] | None = None) -> None:
        """Every numeric field of an epoch record as a scalar; (H, W, 3) uint8 arrays as images."""
        if self.writer is None:
            return
        step = int(record["epoch"])
        for key, value in record.items():
            if key in ("epoch", "step") or not isinstance(value, (int, float)) or not math.isfinite(value):
                continue
            tag = key if "/" in key else f"train/{key}"
            self.writer.add_scalar(tag, float(value), step)
        for tag, image in (images or {}).items():
            self.writer.add_image(tag, image, step, dataformats="HWC")
        self.writer.flush()

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            self.writer = None
