"""ASMoE sensor routers: map sensor tokens (N, S, d) and a validity mask (N, S) to weights.

Every router returns weights of shape (N, S, 1) (one weight per sensor) or (N, S, d) (per-dimension,
the 'feature_attention' variant), positive over valid sensors, exactly 0 for invalid ones, summing
to 1 over sensors. A step with no valid sensor gets all-zero weights (nothing to fuse).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


def masked_softmax(logits: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """Softmax over dim 1 (sensors) of (N, S, k) logits restricted to `valid` (N, S)."""
    mask = valid.unsqueeze(-1).expand_as(logits)
    logits = logits.masked_fill(~mask, float("-inf"))
    any_valid = mask.any(dim=1, keepdim=True)
    logits = torch.where(any_valid, logits, torch.zeros_like(logits))
    weights = torch.softmax(logits, dim=1)
    return torch.where(mask, weights, torch.zeros_like(weights))


def mlp(din: int, hidden: int, dout: int, out_bias: bool = True) -> nn.Sequential:
    return nn.Sequential(nn.Linear(din, hidden), nn.GELU(), nn.Linear(hidden, dout, bias=out_bias))


# A logit head shared by all sensors gets no output bias: the softmax over sensors cancels it.


class _SensorAttention(nn.Module):
    """Multi-head attention across sensors (invalid sensors are not attended to)."""

    def __init__(self, d_model: int, heads: int):
        super().__init__()
        self.attn = nn.MultiheadAttention(d_model, heads, batch_first=True)

    def forward(self, x: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
        # a row with no valid sensor would make attention NaN; let it attend everywhere (its weights are 0 anyway)
        pad = ~valid & valid.any(dim=1, keepdim=True)
        y, _ = self.attn(x, x, x, key_padding_mask=pad, need_weights=False)
        return y


class AttentionRouter(nn.Module):
    """Per-sensor attention (the paper's default): MHA across sensors, shared MLP -> logit per sensor.

    `residual` (`model.router_residual`, default) scores x + MHA(x), as in a transformer block;
    `residual=False` scores MHA(X) alone, the paper's Eq. 2-4. Without the residual every sensor's
    routing token is an attention-weighted mix of all sensors' tokens, near the same mix for all of them
    at init: a degraded sensor then moves every logit alike and the softmax cancels it, so the router
    cannot learn to single that sensor out (tests/models/test_router_sensor_identity.py).
    """

    def __init__(self, d_model: int, heads: int, hidden: int, num_sensors: int, residual: bool = True):
        super().__init__()
        self.residual = residual
        self.attn = _SensorAttention(d_model, heads)
        self.route = mlp(d_model, hidden, 1, out_bias=False)

    def forward(self, x: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
        y = self.attn(x, valid)
        return masked_softmax(self.route(x + y if self.residual else y), valid)


class FeatureAttentionRouter(AttentionRouter):
    """Per-sensor feature attention: as `AttentionRouter` but one weight per feature dimension."""

    def __init__(self, d_model: int, heads: int, hidden: int, num_sensors: int, residual: bool = True):
        super().__init__(d_model, heads, hidden, num_sensors, residual)
        self.route = mlp(d_model, hidden, d_model, out_bias=False)


class NNRouter(nn.Module):
    """Plain gating network: MLP on the concatenated sensor tokens (invalid ones zeroed) -> S logits."""

    def __init__(self, d_model: int, heads: int, hidden: int, num_sensors: int):
        super().__init__()
        self.route = mlp(num_sensors * (d_model + 1), hidden, num_sensors)

    def _tokens(self, x: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
        return x

    def forward(self, x: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
        tokens = self._tokens(x, valid) * valid.unsqueeze(-1)
        flat = torch.cat([tokens, valid.unsqueeze(-1).to(x.dtype)], dim=-1).flatten(1)
        return masked_softmax(self.route(flat).unsqueeze(-1), valid)


class NNAttentionRouter(NNRouter):
    """Gating network on attention-enhanced tokens: cross-sensor MHA (x + MHA(x), or MHA(x) without
    `residual`), then the `NNRouter` MLP."""

    def __init__(self, d_model: int, heads: int, hidden: int, num_sensors: int, residual: bool = True):
        super().__init__(d_model, heads, hidden, num_sensors)
        self.residual = residual
        self.attn = _SensorAttention(d_model, heads)

    def _tokens(self, x: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
        y = self.attn(x, valid)
        return x + y if self.residual else y


class UncertaintyRouter(nn.Module):
    """Inverse-variance weighting: each sensor predicts a log-variance, w_s ∝ exp(-log σ_s²)."""

    def __init__(self, d_model: int, heads: int, hidden: int, num_sensors: int):
        super().__init__()
        self.log_var = mlp(d_model, hidden, 1, out_bias=False)

    def forward(self, x: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
        return masked_softmax(-self.log_var(x), valid)


class GATRouter(nn.Module):
    """Graph attention (GAT, Veličković et al.) on the fully connected graph of valid sensors."""

    def __init__(self, d_model: int, heads: int, hidden: int, num_sensors: int):
        super().__init__()
        self.lin = nn.Linear(d_model, hidden, bias=False)
        self.att_src = nn.Parameter(torch.empty(hidden))
        self.att_dst = nn.Parameter(torch.empty(hidden))
        nn.init.normal_(self.att_src, std=hidden ** -0.5)
        nn.init.normal_(self.att_dst, std=hidden ** -0.5)
        self.route = nn.Linear(hidden, 1, bias=False)

    def forward(self, x: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
        h = self.lin(x)                                                        # (N, S, H)
        e = F.leaky_relu((h @ self.att_dst).unsqueeze(2) + (h @ self.att_src).unsqueeze(1), 0.2)  # (N, S, S)
        edge = valid.unsqueeze(1) & valid.unsqueeze(2)
        e = e.masked_fill(~edge, float("-inf"))
        alpha = torch.nan_to_num(torch.softmax(e, dim=-1), nan=0.0)
        return masked_softmax(self.route(F.elu(alpha @ h)), valid)


ROUTER_CLASSES = {
    "attention": AttentionRouter,
    "nn": NNRouter,
    "nn_attention": NNAttentionRouter,
    "feature_attention": FeatureAttentionRouter,
    "uncertainty": UncertaintyRouter,
    "gat": GATRouter,
}


#: Routers with cross-sensor attention: `residual` (`model.router_residual`) applies to these only.
ATTENTION_ROUTERS = ("attention", "feature_attention", "nn_attention")


def make_router(kind: str, d_model: int, heads: int, hidden: int, num_sensors: int,
                residual: bool = True) -> nn.Module:
    if kind in ATTENTION_ROUTERS:
        return ROUTER_CLASSES[kind](d_model, heads, hidden, num_sensors, residual=residual)
    return ROUTER_CLASSES[kind](d_model, heads, hidden, num_sensors)
