"""Where the model runs, and the one function that moves its inputs there (used by models and train alike).

Training batches, validation windows, whole-sequence prediction and streaming frames all go through
`batch_to_device`, so no path can hand the model tensors on another device. `resolve_device` turns the
config's `train.device` (`auto`, `cpu`, `cuda`, `cuda:1`, ...) into a `torch.device`; under torchrun a
CUDA run uses `cuda:LOCAL_RANK`, one GPU per process.
"""

from __future__ import annotations

import os
from typing import Any

import torch

from admbench.errors import ConfigError


def auto_device() -> str:
    """What ``auto`` means: ``cuda`` when this torch sees a usable GPU, else ``cpu``."""
    return "cuda" if torch.cuda.is_available() else "cpu"


def resolve_device(spec: str | torch.device | None = "auto", option: str = "train.device") -> torch.device:
    """`auto` -> CUDA when available else CPU; plain `cuda` under torchrun -> `cuda:LOCAL_RANK`.

    ``option`` names what the user set (``train.device`` in a config, ``--device`` on predict)."""
    spec = "auto" if spec is None else str(spec)
    if spec == "auto":
        spec = auto_device()
    try:
        device = torch.device(spec)
    except RuntimeError as exc:
        raise ConfigError(f"{option}: {spec!r} is not a device (auto, cpu, cuda, cuda:N)") from exc
    if device.type == "cuda":
        if not torch.cuda.is_available():
            why = (f"the installed torch {torch.__version__} is a CPU build" if torch.version.cuda is None
                   else "this machine has no usable CUDA device")
            raise ConfigError(f"{option}: {spec!r} asked for, but {why} (use --device cpu or auto)")
        if device.index is None:
            device = torch.device("cuda", int(os.environ.get("LOCAL_RANK", "0")))
    return device


def model_device(model: torch.nn.Module) -> torch.device:
    """The device of a model's first parameter (CPU for a model without parameters)."""
    for p in model.parameters():
        return p.device
    return torch.device("cpu")


def batch_to_device(obj: Any, device: torch.device | str) -> Any:
    """Tensors of a (nested) dict / list moved to ``device``; other values unchanged.

    Pinned CPU tensors copy asynchronously to a GPU (``non_blocking``); the copy is ordered before the
    kernels that use it on the same stream.
    """
    if isinstance(obj, torch.Tensor):
        return obj.to(device, non_blocking=True)
    if isinstance(obj, dict):
        return {k: batch_to_device(v, device) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(batch_to_device(v, device) for v in obj)
    return obj


def to_model_batch(batch: dict[str, Any], device: torch.device | str) -> tuple[dict[str, Any], torch.Tensor | None]:
    """Collated dataset items -> (model input dict with ``valid``, target relative poses or None), on ``device``."""
    moved = batch_to_device({"inputs": batch["inputs"], "valid": batch["valid"], "target": batch.get("target")},
                            device)
    inputs = dict(moved["inputs"])
    inputs["valid"] = moved["valid"]
    return inputs, moved["target"]
