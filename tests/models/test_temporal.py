"""The Mamba path choice is explicit; the pure-PyTorch path and the GRU alternative are causal."""

from __future__ import annotations

import pytest
import torch

from admbench.models.temporal import FUSED, PURE, GRUTemporal, MambaTemporal, select_mamba_path


def test_path_selection_is_explicit():
    assert select_mamba_path("cpu", "auto", available=True) == PURE
    assert select_mamba_path("cuda", "auto", available=True) == FUSED
    assert select_mamba_path("cuda", "auto", available=False) == PURE
    assert select_mamba_path("cuda", "off", available=True) == PURE
    with pytest.raises(ValueError, match="mamba_fused"):
        select_mamba_path("cpu", "always")


def test_cpu_forward_uses_pure_pytorch_and_is_causal():
    torch.manual_seed(0)
    net = MambaTemporal(d_model=8, layers=2, d_state=4, expand=2).eval()
    x = torch.randn(2, 7, 8)
    y = net(x)
    assert net.last_path == PURE and not net.mamba.config.use_cuda
    assert y.shape == x.shape
    x2 = x.clone()
    x2[:, 5:] += 3.0  # changing the future must not change the past
    torch.testing.assert_close(net(x2)[:, :5], y[:, :5])
    assert not torch.allclose(net(x2)[:, 5:], y[:, 5:])


def test_gru_temporal_is_causal():
    torch.manual_seed(0)
    net = GRUTemporal(8)
    x = torch.randn(2, 6, 8)
    x2 = x.clone()
    x2[:, 4:] -= 2.0
    torch.testing.assert_close(net(x2)[:, :4], net(x)[:, :4])
