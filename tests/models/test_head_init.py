"""An untrained model predicts almost no motion, so the F2G chain starts far from the geodesic's antipode."""

import torch

from admbench.models.build import build_model


def test_untrained_model_predicts_near_zero_motion():
    torch.manual_seed(0)
    model, _, _ = build_model("tiny", ["model.sensors=LIO"])
    batch = {"lidar": torch.randn(2, 11, 6, 16, 64), "imu": torch.randn(2, 10, 16, 6)}
    with torch.no_grad():
        out = model(batch)
    assert out["euler"].abs().max() < 0.05  # rad; the default init gives ~0.5
    assert out["translation"].abs().max() < 0.05
    # and the heads still train: their inner layers get a gradient through the scaled output layer
    out = model(batch)
    (out["euler"].sum() + out["translation"].sum()).backward()
    assert model.head_rotation.net[1][0].weight.grad.abs().sum() > 0
