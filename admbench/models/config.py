"""The model's configuration schema (the `model:` and `loss:` sections of a config file).

A dataclass rather than a loose dict so that a typo in a config file is an error naming the key,
not a silently ignored setting that changes which ablation is trained.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Mapping

from admbench.errors import ConfigError
from admbench.sensor_sets import SENSOR_SETS  # re-exported: the named configurations
from admbench.sensor_sets import SENSORS as ALL_SENSORS
ROUTERS = ("attention", "nn", "nn_attention", "feature_attention", "uncertainty", "gat")
TEMPORALS = ("mamba", "gru")
TEMPORAL_BLOCKS = ("transformer", "attention")
#: Switches where admbench departs from the paper's equations, with their paper-faithful values
#: (docs/model.md, "The paper vs admbench"); `paper.yaml` sets these, the defaults keep admbench's forms.
PAPER_FORMS = {"router_residual": False, "temporal_block": "attention", "cross_task_residual": False,
               "head_init_scale": 1.0}


@dataclass
class ModelConfig:
    """Architecture and ablation switches of ADM-Fusion (paper §III, Table V)."""

    sensors: list[str] = field(default_factory=lambda: list(SENSOR_SETS["RLVIO"]))
    d_model: int = 256
    heads: int = 4
    dropout: float = 0.0
    # encoders
    imu_hidden: int = 128
    resnet_depth: int = 18
    resnet_weights: str | None = None
    resnet_width: int = 64  # channels of the first stage; 64 = torchvision's ResNet (weight files need it)
    lidar_channels: list[int] = field(default_factory=lambda: [16, 32, 64])
    lidar_motion_channels: list[int] = field(default_factory=lambda: [128, 128])
    radar_channels: list[int] = field(default_factory=lambda: [64, 96, 128])
    radar_blocks: int = 2
    # temporal module (before fusion)
    temporal: str = "mamba"
    temporal_layers: int = 1
    mamba_d_state: int = 16
    mamba_expand: int = 2
    mamba_fused: str = "auto"  # "auto": fused CUDA kernel when importable and on CUDA; "off": pure PyTorch
    # fusion branches
    router_translation: str = "attention"
    router_rotation: str = "attention"
    expert_hidden: int = 512
    router_hidden: int = 128
    post_gru: bool = False
    ffn_hidden: int = 512
    head_hidden: int = 128
    # departures from the paper's equations (PAPER_FORMS holds the paper-faithful values)
    router_residual: bool = True  # True: logits MLP(x + MHA(X)); False: MLP(MHA(X)), paper Eq. 2-4
    temporal_block: str = "transformer"  # "transformer": pre-norm encoder layer with FFN; "attention": MHA(z), Eq. 7
    cross_task_residual: bool = True  # True: q + MHA(LN(q), LN(kv)); False: MHA(q, kv, kv), paper Eq. 8-9
    head_init_scale: float = 0.01  # heads' output weights x this and bias 0 at init; 1.0: PyTorch's init untouched
    # units of the heads' outputs: a head predicts motion / unit. Adam moves every weight by about the
    # learning rate whatever the gradient's size, so a head whose targets are ~0.01 rad (a car's rotation
    # per 10 Hz frame) takes steps 100x coarser, relative to what it predicts, than one predicting metres;
    # rotation_unit 0.01 puts both at the same scale. 1.0 = the heads predict metres and radians directly.
    translation_unit: float = 1.0
    rotation_unit: float = 1.0

    def __post_init__(self) -> None:
        if isinstance(self.sensors, str):
            if self.sensors.upper() not in SENSOR_SETS:
                raise ConfigError(f"model.sensors: unknown sensor set {self.sensors!r} "
                                  f"(known: {', '.join(SENSOR_SETS)}, or a list of {', '.join(ALL_SENSORS)})")
            self.sensors = list(SENSOR_SETS[self.sensors.upper()])
        self.sensors = list(self.sensors)
        bad = [s for s in self.sensors if s not in ALL_SENSORS]
        if bad or not self.sensors or len(set(self.sensors)) != len(self.sensors):
            raise ConfigError(f"model.sensors: {self.sensors!r} must be distinct names from {', '.join(ALL_SENSORS)}")
        for key, allowed in (("router_translation", ROUTERS), ("router_rotation", ROUTERS),
                             ("temporal", TEMPORALS), ("mamba_fused", ("auto", "off")),
                             ("temporal_block", TEMPORAL_BLOCKS)):
            if getattr(self, key) not in allowed:
                raise ConfigError(f"model.{key}: {getattr(self, key)!r} is not one of {', '.join(allowed)}")
        if self.resnet_depth not in (18, 34):
            raise ConfigError(f"model.resnet_depth: {self.resnet_depth!r} must be 18 or 34")
        for key in ("router_residual", "cross_task_residual"):
            if not isinstance(getattr(self, key), bool):
                raise ConfigError(f"model.{key}: {getattr(self, key)!r} must be true or false")
        for key in ("translation_unit", "rotation_unit", "head_init_scale"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise ConfigError(f"model.{key}: {value!r} must be a number > 0")
            setattr(self, key, float(value))
        if self.d_model % self.heads:
            raise ConfigError(f"model.d_model ({self.d_model}) must be divisible by model.heads ({self.heads})")
        if len(self.lidar_channels) < 1 or len(self.radar_channels) != 3:
            raise ConfigError("model.lidar_channels needs >= 1 entry and model.radar_channels exactly 3 (three stages)")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | "ModelConfig") -> "ModelConfig":
        """Build from a config's `model:` mapping; unknown keys are refused (typos change ablations)."""
        if isinstance(data, ModelConfig):
            return data
        from admbench.config_types import dataclass_from_section

        return dataclass_from_section(cls, "model", data)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass
class LossConfig:
    """Loss weights (paper §III-F): Huber delta, initial log-variances, balance coefficient."""

    lambda_bal: float = 0.1
    balance: bool = True
    huber_delta: float = 1.0
    s_t_init: float = 0.0
    s_r_init: float = 0.0

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | "LossConfig") -> "LossConfig":
        if isinstance(data, LossConfig):
            return data
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"loss: unknown key(s) {', '.join(f'loss.{k}' for k in unknown)} (known: "
                              f"{', '.join(sorted(known))})")
        return cls(**dict(data))
