"""The ADM-Fusion model (paper §III): encoders, temporal module, ASMoE fusion branches, losses."""

from admbench.models.build import build_model, model_from_config
from admbench.models.config import ROUTERS, SENSOR_SETS, LossConfig, ModelConfig
from admbench.models.losses import ADMFusionLoss
from admbench.models.model import ADMFusion
from admbench.models.streaming import StreamingADMFusion
from admbench.models.summary import format_parameter_table, parameter_table

__all__ = [
    "ADMFusion",
    "ADMFusionLoss",
    "LossConfig",
    "ModelConfig",
    "ROUTERS",
    "SENSOR_SETS",
    "StreamingADMFusion",
    "build_model",
    "format_parameter_table",
    "model_from_config",
    "parameter_table",
]
