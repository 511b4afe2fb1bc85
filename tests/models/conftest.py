"""Small model configs and random batches with the shapes of DESIGN §3 (reduced resolution)."""

from __future__ import annotations

import pytest
import torch

SIZES = {"lidar": (6, 8, 32), "rgb": (3, 32, 32), "radar": (3, 16, 16)}


def small_config(**overrides) -> dict:
    cfg = dict(sensors="RLVIO", d_model=16, heads=2, imu_hidden=8, resnet_depth=18, lidar_channels=[4, 8],
               lidar_motion_channels=[8], radar_channels=[4, 4, 8], radar_blocks=1, mamba_d_state=4,
               expert_hidden=16, router_hidden=8, ffn_hidden=16, head_hidden=8)
    cfg.update(overrides)
    return cfg


def random_batch(sensors, b: int = 2, t: int = 3, seed: int = 0) -> dict:
    g = torch.Generator().manual_seed(seed)
    batch = {s: torch.randn(b, t + 1, *SIZES[s], generator=g) for s in sensors if s != "imu"}
    if "imu" in sensors:
        batch["imu"] = torch.randn(b, t, 16, 6, generator=g)
        batch["gyro_rotation"] = torch.eye(3).expand(b, t, 3, 3).clone()   # `model.imu_prior: gyro` (no turn)
    if "lidar" in sensors:
        batch["scan_translation"] = torch.zeros(b, t, 3)                  # `model.lidar_prior: scan` (no motion)
    batch["valid"] = {s: torch.ones(b, t, dtype=torch.bool) for s in sensors}
    return batch


@pytest.fixture
def make_config():
    return small_config


@pytest.fixture
def make_batch():
    return random_batch
