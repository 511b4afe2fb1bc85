"""Per-sensor temporal modules along the window: Mamba (default) or GRU (the ablation's alternative).

Mamba runs through `mambapy` (pure PyTorch, parallel scan). `mamba_ssm`'s fused CUDA selective scan
is used only when it is importable, the input is on CUDA and the config allows it; the choice is
made by `select_mamba_path`, so which path ran is explicit and testable. Both paths give the same outputs
(tests/train/test_gpu.py, on a CUDA machine); inside bf16/fp16 autocast the fused scan runs in fp32.
"""

from __future__ import annotations

import importlib.util

import torch
from mambapy.mamba import Mamba, MambaConfig
from torch import nn

PURE = "pytorch"
FUSED = "fused-cuda"


def fused_kernel_available() -> bool:
    """True when `mamba_ssm` (the official CUDA selective scan) can be imported."""
    return importlib.util.find_spec("mamba_ssm") is not None


def select_mamba_path(device: torch.device | str, mode: str = "auto", available: bool | None = None) -> str:
    """`FUSED` only for mode 'auto' on a CUDA device with the kernel importable, else `PURE`."""
    if mode not in ("auto", "off"):
        raise ValueError(f"mamba_fused must be 'auto' or 'off', got {mode!r}")
    available = fused_kernel_available() if available is None else available
    return FUSED if mode == "auto" and torch.device(device).type == "cuda" and available else PURE


class MambaTemporal(nn.Module):
    """A residual Mamba stack (mambapy) over (B, T, d), with a final LayerNorm."""

    def __init__(self, d_model: int, layers: int, d_state: int, expand: int, fused: str = "auto"):
        super().__init__()
        self.fused = fused
        self.mamba = Mamba(MambaConfig(d_model=d_model, n_layers=layers, d_state=d_state, expand_factor=expand))
        self.norm = nn.LayerNorm(d_model)
        self.last_path = PURE

    def _set_path(self, device: torch.device) -> None:
        path = select_mamba_path(device, self.fused)
        if path == FUSED and not hasattr(self.mamba.layers[0].mixer, "selective_scan_cuda"):
            from mamba_ssm.ops.selective_scan_interface import selective_scan_fn  # noqa: PLC0415
            for layer in self.mamba.layers:
                layer.mixer.selective_scan_cuda = selective_scan_fn
        self.mamba.config.use_cuda = path == FUSED  # shared by every layer's mixer
        self.last_path = path

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        self._set_path(x.device)
        if self.last_path == FUSED and torch.is_autocast_enabled(x.device.type):
            # mambapy's CUDA path takes fp32 only: the selective scan runs outside bf16/fp16 autocast
            with torch.autocast(x.device.type, enabled=False):
                return self.norm(self.mamba(x.float()))
        return self.norm(self.mamba(x))


class GRUTemporal(nn.Module):
    """Residual GRU over (B, T, d): the 'pre-GRU' ablation, also used as the optional post-fusion GRU."""

    def __init__(self, d_model: int, layers: int = 1):
        super().__init__()
        self.gru = nn.GRU(d_model, d_model, num_layers=layers, batch_first=True)
        self.norm = nn.LayerNorm(d_model)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.norm(x + self.gru(x)[0])
