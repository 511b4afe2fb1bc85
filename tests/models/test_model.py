"""ADMFusion end to end on small tensors: every sensor set and router variant."""

from __future__ import annotations

import pytest
import torch

from admbench.errors import ConfigError, InputError
from admbench.geometry import torch_se3
from admbench.models import ROUTERS, SENSOR_SETS, ADMFusion, ADMFusionLoss


def _check_weights(w: torch.Tensor, valid: torch.Tensor) -> None:
    assert torch.all(w[valid] > 0)
    assert torch.all(w[~valid] == 0)
    torch.testing.assert_close(w.sum(-1), torch.ones(w.shape[:2]), atol=1e-5, rtol=0)


def _grad_check(model: ADMFusion, batch: dict, unused: tuple[str, ...] = ()) -> None:
    """Every trainable parameter gets a non-zero gradient from the total loss (but names containing one of
    ``unused``: parts that cannot matter for this input)."""
    model.train()
    out = model(batch)
    b, t = out["translation"].shape[:2]
    target = torch_se3.translation_euler_to_pose(0.5 * torch.randn(b, t, 3), 0.1 * torch.randn(b, t, 3))
    loss_fn = ADMFusionLoss(lambda_bal=1.0)
    loss_fn(out, target)["total"].backward()
    missing = [n for n, p in model.named_parameters() if (p.grad is None or not torch.any(p.grad != 0))
               and not any(u in n for u in unused)]
    assert not missing, f"parameters without gradient: {missing}"
    assert loss_fn.s_t.grad is not None and loss_fn.s_r.grad is not None


@pytest.mark.parametrize("set_name", list(SENSOR_SETS))
def test_sensor_sets_shapes_weights_gradients(set_name, make_config, make_batch):
    torch.manual_seed(0)
    model = ADMFusion(make_config(sensors=set_name))
    sensors = SENSOR_SETS[set_name]
    batch = make_batch(sensors, b=2, t=3)
    if "imu" in sensors:
        batch["valid"]["imu"][0, 0] = False  # frame 0 of a sequence: no IMU window
    out = model(batch)
    s = len(sensors)
    assert out["sensors"] == sensors
    assert out["translation"].shape == (2, 3, 3) and out["euler"].shape == (2, 3, 3)
    valid = torch.ones(2, 3, s, dtype=torch.bool)
    if "imu" in sensors:
        valid[0, 0, sensors.index("imu")] = False
    for branch in ("translation", "rotation"):
        assert out["weights"][branch].shape == (2, 3, s)
        _check_weights(out["weights"][branch], valid)
    # one sensor alone (LO, VO): its weight is 1 whatever the router says, so the router learns nothing,
    # and with no invalid frame the learned "missing" token is not used
    _grad_check(model, batch, unused=(".router.", "missing") if s == 1 else ())


@pytest.mark.parametrize("router", ROUTERS)
def test_router_variants(router, make_config, make_batch):
    torch.manual_seed(0)
    model = ADMFusion(make_config(sensors=["lidar", "radar", "imu"], router_translation=router,
                                  router_rotation=router))
    batch = make_batch(["lidar", "radar", "imu"], b=2, t=3)
    batch["valid"]["imu"][:, 1] = False
    batch["valid"]["radar"][1, 2] = False
    out = model(batch)
    valid = torch.stack([batch["valid"][s] for s in ("lidar", "radar", "imu")], dim=-1)
    for branch in ("translation", "rotation"):
        _check_weights(out["weights"][branch], valid)
    _grad_check(model, batch)


def test_masked_sensor_does_not_influence_outputs(make_config, make_batch):
    """An invalid IMU step must not leak its (garbage) values into the prediction."""
    torch.manual_seed(0)
    model = ADMFusion(make_config(sensors="LIO")).eval()
    batch = make_batch(["lidar", "imu"], b=1, t=3)
    batch["valid"]["imu"][0, 1] = False
    out_a = model(batch)
    batch["imu"][0, 1] = 1e3 * torch.randn(16, 6)
    out_b = model(batch)
    torch.testing.assert_close(out_a["translation"], out_b["translation"])
    torch.testing.assert_close(out_a["euler"], out_b["euler"])


def test_hybrid_router_and_temporal_ablations(make_config, make_batch):
    torch.manual_seed(0)
    cfg = make_config(sensors="LIO", router_translation="nn", router_rotation="attention", temporal="gru",
                      post_gru=True)
    model = ADMFusion(cfg)
    assert type(model.branch_translation.asmoe.router).__name__ == "NNRouter"
    assert type(model.branch_rotation.asmoe.router).__name__ == "AttentionRouter"
    assert type(model.temporal["lidar"]).__name__ == "GRUTemporal"
    assert model.branch_rotation.post_gru is not None
    batch = make_batch(["lidar", "imu"], b=2, t=3)
    batch["valid"]["imu"][:, 0] = False
    _grad_check(model, batch)


def test_valid_key_with_store_suffix_is_accepted(make_config, make_batch):
    model = ADMFusion(make_config(sensors="LIO")).eval()
    batch = make_batch(["lidar", "imu"], b=1, t=2)
    batch["valid"] = {"imu_valid": torch.tensor([[False, True]])}
    w = model(batch)["weights"]["translation"]
    assert w[0, 0, 1] == 0 and w[0, 1, 1] > 0


def test_bad_batches_and_configs_are_clear_errors(make_config, make_batch):
    model = ADMFusion(make_config(sensors="LVIO"))
    batch = make_batch(["lidar", "imu"], b=1, t=2)
    with pytest.raises(InputError, match="no 'rgb' tensor"):
        model(batch)
    batch = make_batch(["lidar", "rgb", "imu"], b=1, t=2)
    batch["imu"] = batch["imu"][:, :1]
    with pytest.raises(InputError, match="'imu'.*other sensors"):
        model(batch)
    with pytest.raises(ConfigError, match="unknown key"):
        ADMFusion(make_config(routr="nn"))
    with pytest.raises(ConfigError, match="router_rotation"):
        ADMFusion(make_config(router_rotation="moe"))
    with pytest.raises(ConfigError, match="sensor set"):
        ADMFusion(make_config(sensors="LRIO"))
