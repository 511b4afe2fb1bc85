"""Streaming inference: per-frame and per-step encoder features are cached across calls.

Window inference re-encodes all T steps for every new frame; here a new frame costs one encoder
pass per sensor, and only the (cheap) temporal and fusion stages run over the cached window.
The outputs equal window inference on the same T+1 frames (the model must be in eval mode).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from typing import Any

import torch

from admbench.config.fields import default_of
from admbench.config.train import TrainConfig
from admbench.device import batch_to_device, model_device
from admbench.errors import InputError
from admbench.models.model import ADMFusion, lookup_valid


class StreamingADMFusion:
    """Feed frames one at a time with `push`; get the outputs of the latest window of <= T steps."""

    def __init__(self, model: ADMFusion, window: int = default_of(TrainConfig, "window")):
        if window < 1:
            raise ValueError(f"window must be >= 1, got {window}")
        self.model, self.window = model, window
        self.reset()

    def reset(self) -> None:
        """Forget all cached frames (start of a new sequence)."""
        self._prev: dict[str, torch.Tensor] = {}
        #: per cached step: features, validity, the gyro's rotation, the scans' translation (the last two optional)
        self._steps: deque[tuple] = deque(maxlen=self.window)
        self.frames_seen = 0

    @torch.no_grad()
    def push(self, frame: Mapping[str, Any]) -> dict[str, Any] | None:
        """Add one frame: sensor tensors without the time axis (`lidar` (B, 6, H, W), `imu` (B, 16, 6): the
        window ending at this frame), optional `valid` {sensor: (B,) bool}, `gyro_rotation` (B, 3, 3) (needed by
        `model.imu_prior: gyro`) and `scan_translation` (B, 3) (needed by `model.lidar_prior: scan`). Returns the
        model outputs for the cached steps (newest last), or None for the first frame, which has no step yet."""
        model = self.model
        missing = [s for s in model.sensors if s not in frame]
        if missing:
            raise InputError(f"frame {self.frames_seen} has no {missing} tensor(s)", frame=self.frames_seen)
        frame = batch_to_device(dict(frame), model_device(model))
        cur = {s: model.encode_frame(s, frame[s]) for s in model.sensors if s != "imu"}
        first = not self._prev
        if not first:
            feats = [model.encode_step(s, self._prev.get(s), frame[s] if s == "imu" else cur[s])
                     for s in model.sensors]
            feats = torch.stack(feats, dim=1)
            b = feats.shape[0]
            valid = torch.stack([self._flags(frame.get("valid"), s, b, feats.device) for s in model.sensors], dim=1)
            self._steps.append((feats, valid, frame.get("gyro_rotation"), frame.get("scan_translation")))
        self._prev = cur
        self.frames_seen += 1
        if first:
            return None
        feats = torch.stack([step[0] for step in self._steps], dim=1)
        valid = torch.stack([step[1] for step in self._steps], dim=1)
        priors = []
        for i in (2, 3):   # the gyro's rotations, the scans' translations: only where every cached step has one
            given = [step[i] for step in self._steps]
            priors.append(torch.stack(given, dim=1) if all(g is not None for g in given) else None)
        return model.forward_features(feats, valid, *priors)

    @staticmethod
    def _flags(valid: Mapping[str, Any] | None, sensor: str, b: int, device: torch.device) -> torch.Tensor:
        flags = lookup_valid(valid, sensor)
        if flags is None:
            return torch.ones(b, dtype=torch.bool, device=device)
        return torch.as_tensor(flags, device=device).reshape(b).bool()
