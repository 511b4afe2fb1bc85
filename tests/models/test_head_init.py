"""An untrained model predicts almost no motion, so the F2G chain starts far from the geodesic's antipode."""

import torch

from admbench.models.build import build_model


def test_untrained_model_predicts_near_zero_motion():
    torch.manual_seed(0)
    model, _, _ = build_model("tiny", ["model.sensors=LIO"])
    batch = {"lidar": torch.randn(2, 11, 6, 16, 64), "imu": torch.randn(2, 10, 16, 6),
             "gyro_rotation": torch.eye(3).expand(2, 10, 3, 3),   # tiny's gyro prior, here without a turn
             "scan_translation": torch.zeros(2, 10, 3)}             # and its scan prior, here without motion
    with torch.no_grad():
        out = model(batch)
    assert out["euler"].abs().max() < 0.05  # rad; the default init gives ~0.5
    assert out["translation"].abs().max() < 0.05
    # and the heads still train: their inner layers get a gradient through the scaled output layer
    out = model(batch)
    (out["euler"].sum() + out["translation"].sum()).backward()
    assert model.head_rotation.net[1][0].weight.grad.abs().sum() > 0


def test_output_units_scale_what_the_heads_predict_and_one_adam_step_with_them():
    """rotation_unit u: the same weights predict u x the rotation, and one AdamW step (which moves every
    weight by ~lr whatever the gradient) changes the rotation output u times as much."""
    import pytest

    from admbench.errors import ConfigError

    batch = {"lidar": torch.randn(2, 11, 6, 16, 64), "imu": torch.randn(2, 10, 16, 6),
             "gyro_rotation": torch.eye(3).expand(2, 10, 3, 3),   # tiny's gyro prior, here without a turn
             "scan_translation": torch.zeros(2, 10, 3)}             # and its scan prior, here without motion
    changes = {}
    for unit in (1.0, 0.01):
        torch.manual_seed(0)
        model, _, _ = build_model("tiny", ["model.sensors=LIO", f"model.rotation_unit={unit}"])
        model.eval()
        with torch.no_grad():
            before = model(batch)["euler"]
        opt = torch.optim.AdamW(model.head_rotation.parameters(), lr=1e-3)
        model(batch)["euler"].sum().backward()
        opt.step()
        with torch.no_grad():
            after = model(batch)
        changes[unit] = (after["euler"] - before).abs().mean().item()
        if unit == 1.0:
            reference = before
        else:
            torch.testing.assert_close(before, reference * 0.01)
            assert after["translation"].abs().max() < 0.05
    assert changes[0.01] == pytest.approx(changes[1.0] * 0.01, rel=0.05)
    for bad in ("0", "-1", "true"):
        with pytest.raises(ConfigError, match="rotation_unit"):
            build_model("tiny", [f"model.rotation_unit={bad}"])
