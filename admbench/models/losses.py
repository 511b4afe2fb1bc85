"""ADM-Fusion's training loss (paper §III-F): F2F + F2G pose terms, homoscedastic weights, balance.

L_pose = e^{-s_t}(L^t_F2F + L^t_F2G) + e^{-s_r}(L^r_F2F + L^r_F2G) + s_t + s_r,
L_total = L_pose + λ_bal · L_bal, with L_bal = (1/S) Σ_s (f_s − 1/S)² averaged over both branches.
s_t and s_r are learnable: the trainer must optimise this module's parameters with the model's.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

from admbench.geometry import torch_se3
from admbench.models.config import LossConfig


def huber(pred: torch.Tensor, target: torch.Tensor, delta: float) -> torch.Tensor:
    """Huber loss summed over the 3 vector components, averaged over steps and batch."""
    return F.huber_loss(pred, target, reduction="none", delta=delta).sum(-1).mean()


def balance_loss(weights: torch.Tensor) -> torch.Tensor:
    """(1/S) Σ_s (f_s − 1/S)² with f_s the mean routing weight of sensor s over all (B, T) tokens."""
    s = weights.shape[-1]
    f = weights.reshape(-1, s).mean(dim=0)
    return ((f - 1.0 / s) ** 2).mean()


class ADMFusionLoss(nn.Module):
    """Total loss and its terms for predicted relative motions against ground truth (B, T, 4, 4)."""

    def __init__(self, lambda_bal: float = 0.1, huber_delta: float = 1.0, s_t_init: float = 0.0,
                 s_r_init: float = 0.0, balance: bool = True):
        super().__init__()
        self.lambda_bal = float(lambda_bal) if balance else 0.0
        self.huber_delta = float(huber_delta)
        self.s_t = nn.Parameter(torch.tensor(float(s_t_init)))
        self.s_r = nn.Parameter(torch.tensor(float(s_r_init)))

    @classmethod
    def from_config(cls, loss_cfg: Mapping[str, Any] | LossConfig) -> ADMFusionLoss:
        c = LossConfig.from_dict(loss_cfg)
        return cls(c.lambda_bal, c.huber_delta, c.s_t_init, c.s_r_init, c.balance)

    def forward(self, outputs: Mapping[str, Any], target_rel_poses: torch.Tensor) -> dict[str, torch.Tensor]:
        t_pred, e_pred = outputs["translation"], outputs["euler"]
        target = target_rel_poses.to(t_pred.dtype)
        if target.shape != t_pred.shape[:2] + (4, 4):
            raise ValueError(f"target relative poses {tuple(target.shape)} do not match predictions "
                             f"{tuple(t_pred.shape)} (expected (B, T, 4, 4))")
        r_pred = torch_se3.euler_to_matrix(e_pred)
        r_true, t_true = target[..., :3, :3], target[..., :3, 3]
        f2f_t = huber(t_pred, t_true, self.huber_delta)
        f2f_r = torch_se3.so3_geodesic(r_pred, r_true).mean()
        # F2G: chain the window's relative motions into poses relative to its first frame
        g_pred = torch_se3.accumulate(torch_se3.make_pose(r_pred, t_pred))[:, 1:]
        g_true = torch_se3.accumulate(target)[:, 1:]
        f2g_t = huber(g_pred[..., :3, 3], g_true[..., :3, 3], self.huber_delta)
        f2g_r = torch_se3.so3_geodesic(g_pred[..., :3, :3], g_true[..., :3, :3]).mean()
        pose = (torch.exp(-self.s_t) * (f2f_t + f2g_t) + torch.exp(-self.s_r) * (f2f_r + f2g_r)
                + self.s_t + self.s_r)
        weights = outputs["weights"]
        bal = 0.5 * (balance_loss(weights["translation"]) + balance_loss(weights["rotation"]))
        return {
            "total": pose + self.lambda_bal * bal,
            "pose": pose,
            "f2f_translation": f2f_t,
            "f2f_rotation": f2f_r,
            "f2g_translation": f2g_t,
            "f2g_rotation": f2g_r,
            "balance": bal,
            "s_t": self.s_t.detach().clone(),
            "s_r": self.s_r.detach().clone(),
        }
