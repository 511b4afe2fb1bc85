"""The task-decoupled fusion branch: ASMoE, temporal self-attention, cross-task attention, heads."""

from __future__ import annotations

import torch
from torch import nn

from admbench.models.routers import make_router, mlp
from admbench.models.temporal import GRUTemporal


class Expert(nn.Module):
    """e_s = LN(x_s + MLP(x_s)): a residual refinement of one sensor's features for one task."""

    def __init__(self, d_model: int, hidden: int):
        super().__init__()
        self.mlp = mlp(d_model, hidden, d_model)
        self.norm = nn.LayerNorm(d_model)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.norm(x + self.mlp(x))


class ASMoE(nn.Module):
    """Adaptive Sensor Mixture-of-Experts: z = W_o Σ_s w_s e_s with router weights w_s."""

    def __init__(self, num_sensors: int, d_model: int, heads: int, expert_hidden: int, router: str,
                 router_hidden: int, router_residual: bool = True):
        super().__init__()
        self.experts = nn.ModuleList(Expert(d_model, expert_hidden) for _ in range(num_sensors))
        self.router = make_router(router, d_model, heads, router_hidden, num_sensors, residual=router_residual)
        self.out = nn.Linear(d_model, d_model)

    def forward(self, x: torch.Tensor, valid: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """x (N, S, d), valid (N, S) -> fused (N, d), per-sensor weights (N, S)."""
        experts = torch.stack([e(x[:, s]) for s, e in enumerate(self.experts)], dim=1)
        w = self.router(x, valid)                                # (N, S, 1) or (N, S, d)
        return self.out((w * experts).sum(dim=1)), w.mean(dim=-1)


class CrossTaskAttention(nn.Module):
    """A branch querying the other branch.

    `residual` (`model.cross_task_residual`, default): h = q + MHA(LN(q), LN(kv), LN(kv)), a pre-norm
    residual block, so each branch keeps its own features and only adds what the other contributes.
    `residual=False`: h = MHA(q, kv, kv), the paper's Eq. 8-9, where the head sees the attention output alone.
    """

    def __init__(self, d_model: int, heads: int, dropout: float, residual: bool = True):
        super().__init__()
        self.residual = residual
        if residual:
            self.norm_q, self.norm_kv = nn.LayerNorm(d_model), nn.LayerNorm(d_model)
        self.attn = nn.MultiheadAttention(d_model, heads, dropout=dropout, batch_first=True)

    def forward(self, q: torch.Tensor, kv: torch.Tensor) -> torch.Tensor:
        if not self.residual:
            return self.attn(q, kv, kv, need_weights=False)[0]
        k = self.norm_kv(kv)
        return q + self.attn(self.norm_q(q), k, k, need_weights=False)[0]


class TemporalSelfAttention(nn.Module):
    """ẑ = MHA(z): multi-head self-attention over the T steps of a branch, the paper's Eq. 7
    (`model.temporal_block: attention`; no residual, norm or feed-forward layer)."""

    def __init__(self, d_model: int, heads: int, dropout: float):
        super().__init__()
        self.attn = nn.MultiheadAttention(d_model, heads, dropout=dropout, batch_first=True)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return self.attn(z, z, z, need_weights=False)[0]


def make_temporal_block(kind: str, d_model: int, heads: int, ffn_hidden: int, dropout: float) -> nn.Module:
    """'transformer' (default): a pre-norm transformer encoder layer (attention + GELU FFN, both residual);
    'attention': the paper's bare MHA(z) (`TemporalSelfAttention`)."""
    if kind == "attention":
        return TemporalSelfAttention(d_model, heads, dropout)
    return nn.TransformerEncoderLayer(d_model, heads, ffn_hidden, dropout, activation="gelu",
                                      batch_first=True, norm_first=True)


class Head(nn.Module):
    """LayerNorm + two-layer GELU MLP -> 3 values per step.

    With `init_scale` != 1 (`model.head_init_scale`, default `OUTPUT_INIT_SCALE`) the output layer starts
    near zero (weights x init_scale, zero bias), so an untrained model predicts almost no motion. With the
    default init a step's Euler angles start at ~0.5 rad; chained over a window in the F2G loss they pass the
    geodesic's antipode (pi), where its gradient vanishes, and training stalls with large per-step rotations.
    `init_scale` 1.0 leaves PyTorch's init untouched (the paper states none).
    """

    OUTPUT_INIT_SCALE = 0.01

    def __init__(self, d_model: int, hidden: int, init_scale: float = OUTPUT_INIT_SCALE):
        super().__init__()
        self.net = nn.Sequential(nn.LayerNorm(d_model), mlp(d_model, hidden, 3))
        if init_scale != 1.0:
            out = self.net[-1][-1]
            with torch.no_grad():
                out.weight.mul_(init_scale)
                out.bias.zero_()

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return self.net(h)


class Branch(nn.Module):
    """ASMoE over sensors at each step, optional post-fusion GRU, then temporal self-attention over T
    (`temporal_block`: see `make_temporal_block`)."""

    def __init__(self, num_sensors: int, d_model: int, heads: int, expert_hidden: int, router: str,
                 router_hidden: int, ffn_hidden: int, dropout: float, post_gru: bool, router_residual: bool = True,
                 temporal_block: str = "transformer"):
        super().__init__()
        self.asmoe = ASMoE(num_sensors, d_model, heads, expert_hidden, router, router_hidden, router_residual)
        self.post_gru = GRUTemporal(d_model) if post_gru else None
        self.temporal_attn = make_temporal_block(temporal_block, d_model, heads, ffn_hidden, dropout)

    def forward(self, feats: torch.Tensor, valid: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """feats (B, T, S, d), valid (B, T, S) -> ẑ (B, T, d), weights (B, T, S)."""
        b, t, s, d = feats.shape
        z, w = self.asmoe(feats.reshape(b * t, s, d), valid.reshape(b * t, s))
        z = z.reshape(b, t, d)
        if self.post_gru is not None:
            z = self.post_gru(z)
        return self.temporal_attn(z), w.reshape(b, t, s)
