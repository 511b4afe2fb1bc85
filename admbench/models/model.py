"""ADM-Fusion (paper §III): encoders -> per-sensor temporal module -> two fusion branches -> heads.

`ADMFusion(config)(batch)` takes a window of T steps (T+1 frames) and returns per-step relative
translation (x, y, z) and Euler angles (φ, θ, ψ), with the router weights of both branches.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch
from torch import nn

from admbench.errors import InputError
from admbench.geometry import torch_se3
from admbench.models.config import ModelConfig
from admbench.models.encoders import ImageEncoder, IMUEncoder, LidarEncoder, RadarEncoder
from admbench.models.fusion import Branch, CrossTaskAttention, Head
from admbench.models.temporal import GRUTemporal, MambaTemporal
from admbench.store.schema import IMU_SHAPE

FRAME_CHANNELS = {"lidar": 6, "rgb": 3, "radar": 3}


def _make_encoder(sensor: str, cfg: ModelConfig) -> nn.Module:
    if sensor == "imu":
        return IMUEncoder(cfg.d_model, cfg.imu_hidden)
    if sensor == "rgb":
        return ImageEncoder(cfg.d_model, cfg.resnet_depth, cfg.resnet_weights, cfg.resnet_width)
    if sensor == "lidar":
        return LidarEncoder(cfg.d_model, cfg.lidar_channels, cfg.lidar_motion_channels)
    return RadarEncoder(cfg.d_model, cfg.radar_channels, cfg.radar_blocks)


def _make_temporal(cfg: ModelConfig) -> nn.Module:
    if cfg.temporal == "mamba":
        return MambaTemporal(cfg.d_model, cfg.temporal_layers, cfg.mamba_d_state, cfg.mamba_expand, cfg.mamba_fused)
    return GRUTemporal(cfg.d_model, cfg.temporal_layers)


def lookup_valid(valid: Mapping[str, torch.Tensor] | None, sensor: str) -> torch.Tensor | None:
    """A sensor's validity flags under its own name or `<name>_valid` (the store's array name)."""
    if not valid:
        return None
    flags = valid.get(sensor)
    return valid.get(f"{sensor}_valid") if flags is None else flags


class ADMFusion(nn.Module):
    """The ADM-Fusion odometry network for any sensor subset (LIO, VIO, LVIO, RLVIO)."""

    def __init__(self, config: ModelConfig | Mapping[str, Any]):
        super().__init__()
        cfg = ModelConfig.from_dict(config)
        self.config = cfg
        self.sensors = list(cfg.sensors)
        s, d = len(self.sensors), cfg.d_model
        self.encoders = nn.ModuleDict({name: _make_encoder(name, cfg) for name in self.sensors})
        self.temporal = nn.ModuleDict({name: _make_temporal(cfg) for name in self.sensors})
        # an invalid step's features are replaced by a learned per-sensor token before the temporal module
        self.missing = nn.Parameter(torch.zeros(s, d))
        common = dict(num_sensors=s, d_model=d, heads=cfg.heads, expert_hidden=cfg.expert_hidden,
                      router_hidden=cfg.router_hidden, ffn_hidden=cfg.ffn_hidden, dropout=cfg.dropout,
                      post_gru=cfg.post_gru, router_residual=cfg.router_residual,
                      temporal_block=cfg.temporal_block)
        self.branch_translation = Branch(router=cfg.router_translation, **common)
        self.branch_rotation = Branch(router=cfg.router_rotation, **common)
        self.cross_translation = CrossTaskAttention(d, cfg.heads, cfg.dropout, cfg.cross_task_residual)
        self.cross_rotation = CrossTaskAttention(d, cfg.heads, cfg.dropout, cfg.cross_task_residual)
        self.head_translation = Head(d, cfg.head_hidden, cfg.head_init_scale)
        self.head_rotation = Head(d, cfg.head_hidden, cfg.head_init_scale)

    # ---- encoders -------------------------------------------------------------------------------
    def encode_frame(self, sensor: str, frames: torch.Tensor) -> torch.Tensor:
        """Per-frame part of a camera/LiDAR/radar encoder on (N, C, H, W)."""
        return self.encoders[sensor].frame(frames)

    def encode_step(self, sensor: str, prev: torch.Tensor | None, cur: torch.Tensor) -> torch.Tensor:
        """One step's d-vector from two per-frame caches (or, for the IMU, its (N, 16, 6) window)."""
        if sensor == "imu":
            return self.encoders["imu"](cur)
        return self.encoders[sensor].pair(prev, cur)

    def encode_window(self, batch: Mapping[str, Any]) -> tuple[torch.Tensor, torch.Tensor]:
        """Batch dict -> step features (B, T, S, d) and validity (B, T, S)."""
        b, t = self.check_batch(batch)
        feats = []
        for name in self.sensors:
            x = batch[name]
            if name == "imu":
                f = self.encode_step("imu", None, x.reshape(b * t, *x.shape[2:]))
            else:
                cache = self.encode_frame(name, x.reshape(b * (t + 1), *x.shape[2:]))
                cache = cache.reshape(b, t + 1, *cache.shape[1:])
                f = self.encode_step(name, cache[:, :-1].flatten(0, 1), cache[:, 1:].flatten(0, 1))
            feats.append(f.reshape(b, t, -1))
        return torch.stack(feats, dim=2), self.valid_mask(batch.get("valid"), b, t, feats[0].device)

    def valid_mask(self, valid: Mapping[str, torch.Tensor] | None, b: int, t: int,
                   device: torch.device) -> torch.Tensor:
        cols = []
        for name in self.sensors:
            flags = lookup_valid(valid, name)
            if flags is None:
                cols.append(torch.ones(b, t, dtype=torch.bool, device=device))
                continue
            flags = torch.as_tensor(flags, device=device)
            if flags.shape != (b, t):
                raise InputError(f"valid[{name!r}] has shape {tuple(flags.shape)}, expected (B, T) = {(b, t)}")
            cols.append(flags.bool())
        return torch.stack(cols, dim=-1)

    def check_batch(self, batch: Mapping[str, Any]) -> tuple[int, int]:
        """(B, T) of a window batch; a missing or mis-shaped sensor tensor is an InputError naming it."""
        bt = None
        for name in self.sensors:
            if name not in batch:
                raise InputError(f"batch has no {name!r} tensor, but the model's sensors are {self.sensors}")
            x = batch[name]
            if name == "imu":
                ok = x.dim() == 4 and tuple(x.shape[2:]) == IMU_SHAPE
                shape = (x.shape[0], x.shape[1]) if ok else None
                want = "(B, T, 16, 6)"
            else:
                ok = x.dim() == 5 and x.shape[2] == FRAME_CHANNELS[name] and x.shape[1] >= 2
                shape = (x.shape[0], x.shape[1] - 1) if ok else None
                want = f"(B, T+1, {FRAME_CHANNELS[name]}, H, W)"
            if not ok:
                raise InputError(f"batch[{name!r}] has shape {tuple(x.shape)}, expected {want}")
            if bt is not None and shape != bt:
                raise InputError(f"batch[{name!r}] gives (B, T) = {shape}, other sensors give {bt}")
            bt = shape
        return bt

    # ---- temporal + fusion ----------------------------------------------------------------------
    def forward_features(self, feats: torch.Tensor, valid: torch.Tensor,
                         gyro_rotation: torch.Tensor | None = None,
                         scan_translation: torch.Tensor | None = None) -> dict[str, Any]:
        """Step features (B, T, S, d) and validity (B, T, S) -> the model's outputs; with `model.imu_prior: gyro`
        also the steps' integrated gyro rotations (B, T, 3, 3), which the rotation head corrects, with
        `model.lidar_prior: scan` the steps' scan translations (B, T, 3), which the translation head corrects."""
        feats = torch.where(valid.unsqueeze(-1), feats, self.missing.to(feats.dtype))
        feats = torch.stack([self.temporal[name](feats[:, :, s]) for s, name in enumerate(self.sensors)], dim=2)
        z_t, w_t = self.branch_translation(feats, valid)
        z_r, w_r = self.branch_rotation(feats, valid)
        h_t = self.cross_translation(z_t, z_r)
        h_r = self.cross_rotation(z_r, z_t)
        euler = self.head_rotation(h_r) * self.config.rotation_unit
        if self.config.imu_prior == "gyro" and "imu" in self.sensors:
            euler = self.apply_gyro_prior(euler, gyro_rotation, valid[..., self.sensors.index("imu")])
        translation = self.head_translation(h_t) * self.config.translation_unit
        if self.config.lidar_prior == "scan" and "lidar" in self.sensors:
            translation = self.apply_scan_prior(translation, scan_translation, valid[..., self.sensors.index("lidar")])
        return {
            "translation": translation,
            "euler": euler,
            "weights": {"translation": w_t, "rotation": w_r},
            "sensors": list(self.sensors),
        }

    @staticmethod
    def apply_gyro_prior(correction: torch.Tensor, gyro_rotation: torch.Tensor | None,
                         imu_valid: torch.Tensor) -> torch.Tensor:
        """Euler (B, T, 3) of R_gyro @ R(correction); an invalid IMU step's prior is the identity."""
        if gyro_rotation is None:
            raise InputError("model.imu_prior is gyro, but the batch has no 'gyro_rotation' (B, T, 3, 3) "
                             "(admbench.windows.gyro_prior; the store needs the IMU's calibration)")
        b, t = correction.shape[:2]
        if tuple(gyro_rotation.shape) != (b, t, 3, 3):
            raise InputError(f"gyro_rotation has shape {tuple(gyro_rotation.shape)}, expected {(b, t, 3, 3)}")
        eye = torch.eye(3, dtype=correction.dtype, device=correction.device)
        prior = torch.where(imu_valid[..., None, None], gyro_rotation.to(correction.dtype), eye)
        return torch_se3.matrix_to_euler(prior @ torch_se3.euler_to_matrix(correction))

    @staticmethod
    def apply_scan_prior(correction: torch.Tensor, scan_translation: torch.Tensor | None,
                         lidar_valid: torch.Tensor) -> torch.Tensor:
        """Translation (B, T, 3) = t_scan + correction; an invalid LiDAR step's prior is zero."""
        if scan_translation is None:
            raise InputError("model.lidar_prior is scan, but the batch has no 'scan_translation' (B, T, 3) "
                             "(admbench.windows.scan_alignment; the store needs the LiDAR's extrinsic)")
        if tuple(scan_translation.shape) != tuple(correction.shape):
            raise InputError(f"scan_translation has shape {tuple(scan_translation.shape)}, "
                             f"expected {tuple(correction.shape)}")
        prior = torch.where(lidar_valid[..., None], scan_translation.to(correction.dtype), 0.0)
        return prior + correction

    def forward(self, batch: Mapping[str, Any]) -> dict[str, Any]:
        feats, valid = self.encode_window(batch)
        return self.forward_features(feats, valid, batch.get("gyro_rotation"), batch.get("scan_translation"))
