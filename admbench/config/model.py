"""The `model:` and `loss:` sections: architecture, ablation switches and loss weights of ADM-Fusion.

Typed rather than loose dicts so that a typo in a config file is an error naming the key, not a silently
ignored setting that changes which ablation is trained.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from admbench.config.checks import MappingSection, check_choices
from admbench.config.fields import setting
from admbench.errors import ConfigError
from admbench.sensor_sets import SENSOR_SETS
from admbench.sensor_sets import SENSORS as ALL_SENSORS

ROUTERS = ("attention", "nn", "nn_attention", "feature_attention", "uncertainty", "gat")
TEMPORALS = ("mamba", "gru")
TEMPORAL_BLOCKS = ("transformer", "attention")
MAMBA_FUSED = ("auto", "off")
RESNET_DEPTHS = (18, 34)
#: `model.imu_prior`: none = the heads predict the whole motion (the paper); gyro = the rotation head predicts a
#: correction to the step's integrated gyro rotation (`admbench.windows.gyro_prior`), a physics prior.
IMU_PRIORS = ("none", "gyro")
#: `model.lidar_prior`: none = the translation head predicts the whole translation (the paper); scan = a correction to
#: the translation that aligning the step's two scans gives (`admbench.windows.scan_alignment`), a geometric prior.
LIDAR_PRIORS = ("none", "scan")
#: A model size is at most this (the paper's widest layer is 1024).
MODEL_INT_MAX = 8192


def size(default, help: str):
    """A layer size or count: an integer from 1 to MODEL_INT_MAX (a list setting: each entry)."""
    return setting(default, help, low=1, high=MODEL_INT_MAX)


#: Switches where admbench departs from the paper's equations, with their paper-faithful values
#: (docs/model.md, "The paper vs admbench"); `paper.yaml` sets these, the defaults keep admbench's forms.
PAPER_FORMS = {"router_residual": False, "temporal_block": "attention", "cross_task_residual": False,
               "head_init_scale": 1.0}


@dataclass
class ModelConfig(MappingSection):
    """Architecture and ablation switches of ADM-Fusion (paper §III, Table V)."""

    SECTION: ClassVar[str] = "model"

    sensors: list[str] = setting(list(SENSOR_SETS["RLVIO"]), "A sensor set (LO, VO, LIO, VIO, LVIO, RLVIO) or a "
                                 f"list of {', '.join(ALL_SENSORS)}.", string_ok=True)
    d_model: int = size(256, "Feature width of every stage.")
    heads: int = size(4, "Attention heads (d_model must be divisible by it).")
    dropout: float = setting(0.0, "Dropout inside the attention layers and the temporal block's feed-forward layer; "
                             "encoders, experts, routers and heads have none.")
    # encoders
    imu_hidden: int = size(128, "IMU encoder width.")
    resnet_depth: int = size(18, "Image encoder: ResNet-18 or -34.")
    resnet_weights: str | None = setting(None, "A torchvision ImageNet .pth; null = random init (logged).")
    resnet_width: int = size(64, "Channels of the ResNet's first stage; 64 = torchvision's (weight files need it).")
    lidar_channels: list[int] = size([16, 32, 64], "LiDAR encoder stage widths.")
    lidar_motion_channels: list[int] = size([128, 128], "LiDAR frame-pair motion encoder widths.")
    radar_channels: list[int] = size([64, 96, 128], "Radar encoder widths (three stages).")
    radar_blocks: int = size(2, "Residual blocks per radar stage.")
    # temporal module (before fusion)
    temporal: str = setting("mamba", "mamba | gru (Table V: pre-Mamba vs pre-GRU)", choices=TEMPORALS)
    temporal_layers: int = size(1, "Temporal layers per sensor.")
    mamba_d_state: int = size(16, "Mamba state size.")
    mamba_expand: int = size(2, "Mamba expansion factor.")
    mamba_fused: str = setting("auto", "auto: the fused CUDA kernel when importable and on CUDA; off: pure PyTorch",
                               choices=MAMBA_FUSED)
    # fusion branches
    router_translation: str = setting("attention", "Translation branch router.", choices=ROUTERS)
    router_rotation: str = setting("attention", "Rotation branch router.", choices=ROUTERS)
    expert_hidden: int = size(512, "ASMoE expert MLP width.")
    router_hidden: int = size(128, "Router MLP width.")
    post_gru: bool = setting(False, "Table V: post-fusion GRU.")
    ffn_hidden: int = size(512, "Temporal block FFN width.")
    head_hidden: int = size(128, "Output head MLP width.")
    # departures from the paper's equations (PAPER_FORMS holds the paper-faithful values)
    router_residual: bool = setting(True, "True: logits MLP(x + MHA(X)); False: MLP(MHA(X)), paper Eq. 2-4.")
    temporal_block: str = setting("transformer", "transformer: pre-norm encoder layer with FFN; attention: MHA(z), "
                                  "paper Eq. 7", choices=TEMPORAL_BLOCKS)
    cross_task_residual: bool = setting(True, "True: q + MHA(LN(q), LN(kv)); False: MHA(q, kv, kv), paper Eq. 8-9.")
    head_init_scale: float = setting(0.01, "Heads' output weights x this and bias 0 at init; 1.0: PyTorch's init.")
    # units of the heads' outputs: a head predicts motion / unit. Adam moves every weight by about the
    # learning rate whatever the gradient's size, so a head whose targets are ~0.01 rad (a car's rotation
    # per 10 Hz frame) takes steps 100x coarser, relative to what it predicts, than one predicting metres;
    # rotation_unit 0.01 puts both at the same scale. 1.0 = the heads predict metres and radians directly.
    imu_prior: str = setting("none", "none: the rotation head predicts the whole rotation (the paper); gyro: a "
                             "correction to the step's integrated gyro rotation (a physics prior; where the IMU is "
                             "among the sensors)",
                             choices=IMU_PRIORS)
    lidar_prior: str = setting("none", "none: the translation head predicts the whole translation (the paper); scan: "
                               "a correction to the translation that aligning the step's two LiDAR scans gives "
                               "(point-to-plane ICP on the stored images; a geometric prior; where the LiDAR is "
                               "among the sensors)", choices=LIDAR_PRIORS)
    translation_unit: float = setting(1.0, "The translation head predicts motion / this (metres).")
    rotation_unit: float = setting(1.0, "The rotation head predicts motion / this (radians).")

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
        check_choices(self, "model")
        if self.resnet_depth not in RESNET_DEPTHS:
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



@dataclass
class LossConfig(MappingSection):
    """Loss weights (paper §III-F): Huber delta, initial log-variances, balance coefficient."""

    SECTION: ClassVar[str] = "loss"

    lambda_bal: float = setting(0.1, "Weight of the balance loss.")
    balance: bool = setting(True, "Table V: balance loss on/off.")
    huber_delta: float = setting(1.0, "Huber delta of the translation terms.")
    s_t_init: float = setting(0.0, "Initial log-variance of the translation task.")
    s_r_init: float = setting(0.0, "Initial log-variance of the rotation task.")

