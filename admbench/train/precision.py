"""Mixed precision: autocast for the model's forward pass, fp32 for the loss, a gradient scaler for fp16.

The loss (Huber terms, the SO(3) geodesic through arccos, the exp of the log-variances) is computed in fp32
on fp32 copies of the outputs, because bf16's 8-bit mantissa turns small rotation errors into zero.
"""

from __future__ import annotations

from contextlib import nullcontext
from typing import Any

import torch

from admbench.config.train import PRECISION_DTYPES

#: The autocast dtype of each reduced precision `train.precision` allows (fp32 runs without autocast).
DTYPES = {name: getattr(torch, dtype) for name, dtype in PRECISION_DTYPES.items() if dtype is not None}


def autocast(device: torch.device, precision: str):
    """The forward-pass context of a precision (no autocast for fp32)."""
    if precision == "fp32":
        return nullcontext()
    return torch.autocast(device_type=device.type, dtype=DTYPES[precision])


def grad_scaler(device: torch.device, precision: str) -> torch.amp.GradScaler:
    """A loss scaler, active only for fp16 (bf16 has fp32's exponent range and needs none)."""
    return torch.amp.GradScaler(device.type if device.type in ("cuda", "cpu") else "cpu",
                                enabled=precision == "fp16")


def outputs_fp32(out: dict[str, Any]) -> dict[str, Any]:
    """Model outputs with every floating tensor cast to fp32 (the loss is computed from these)."""
    def cast(v):
        if isinstance(v, torch.Tensor) and v.is_floating_point():
            return v.float()
        if isinstance(v, dict):
            return {k: cast(x) for k, x in v.items()}
        return v

    return {k: cast(v) for k, v in out.items()}
