"""Bundled configs: the paper's four-sensor model is ~34 M parameters; tiny builds every sensor set."""

from __future__ import annotations

import pytest

from admbench.config import load_config
from admbench.errors import ConfigError
from admbench.models import SENSOR_SETS, build_model, format_parameter_table, parameter_table


def test_paper_config_has_34m_parameters():
    model, loss, cfg = build_model("paper")
    assert model.sensors == SENSOR_SETS["RLVIO"] and model.config.resnet_depth == 34
    table = parameter_table(model)
    print("\n" + format_parameter_table(table))
    total = table[-1][1]
    assert total == sum(p.numel() for p in model.parameters() if p.requires_grad)
    assert 0.9 * 34e6 <= total <= 1.1 * 34e6
    assert sum(n for k, n in table[:-1]) == total
    assert {k.split(".")[0] for k, _ in table} >= {"encoders", "temporal", "branch_translation", "head_rotation"}


def test_train_section_has_paper_defaults():
    for name in ("paper", "tiny"):
        train = load_config(name)["train"]
        assert train["optimizer"] == "adamw" and train["lr"] == pytest.approx(1e-3)
        assert train["batch_size"] == 4 and train["window"] == 10 and train["epochs"] == 50 and train["stride"] >= 1


@pytest.mark.parametrize("sensors", ["LIO", "[lidar, rgb, imu]", "RLVIO"])
def test_tiny_config_sensor_override(sensors):
    model, loss, cfg = build_model("tiny", [f"model.sensors={sensors}"])
    assert len(model.sensors) == {"LIO": 2, "[lidar, rgb, imu]": 3, "RLVIO": 4}[sensors]
    assert loss.lambda_bal == pytest.approx(cfg.loss.lambda_bal)


def test_balance_switch_and_unknown_keys():
    _, loss, _ = build_model("tiny", ["loss.balance=false"])
    assert loss.lambda_bal == 0.0
    with pytest.raises(ConfigError, match="unknown key"):
        build_model("tiny", ["model.rooter=nn"])


def test_an_unknown_loss_key_is_named_by_its_path():
    from admbench.models.config import LossConfig

    with pytest.raises(ConfigError, match=r"^loss: unknown key\(s\) loss\.lamda_bal \(known: "):
        LossConfig.from_dict({"lamda_bal": 0.1})
