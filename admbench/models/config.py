"""The model's `model:` and `loss:` sections, declared in `admbench.config.model` and re-exported here."""

from admbench.config.model import (  # noqa: F401
                                   IMU_PRIORS,
                                   MAMBA_FUSED,
                                   PAPER_FORMS,
                                   RESNET_DEPTHS,
                                   ROUTERS,
                                   TEMPORAL_BLOCKS,
                                   TEMPORALS,
                                   LossConfig,
                                   ModelConfig,
)
from admbench.sensor_sets import SENSOR_SETS  # noqa: F401 - re-exported: the named configurations
from admbench.sensor_sets import SENSORS as ALL_SENSORS  # noqa: F401
