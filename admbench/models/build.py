"""Build the model and its loss from a config file (bundled name like `tiny`, or a path)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable, Mapping

from admbench.config import load_config
from admbench.config.sections import Sections
from admbench.errors import ConfigError
from admbench.models.losses import ADMFusionLoss
from admbench.models.model import ADMFusion


def model_from_config(cfg: Mapping[str, Any] | Sections) -> tuple[ADMFusion, ADMFusionLoss]:
    """(model, loss) from the typed sections, or from a loaded config mapping with `model:` and `loss:`."""
    if not isinstance(cfg, Sections) and "model" not in cfg:
        raise ConfigError("config has no 'model:' section")
    sections = Sections.from_config(cfg)
    return ADMFusion(sections.model), ADMFusionLoss.from_config(sections.loss)


def build_model(name_or_path: str | Path, overrides: Iterable[str] = ()) -> tuple[ADMFusion, ADMFusionLoss, dict]:
    """Load a config via `admbench.config.load_config` and build (model, loss, resolved config)."""
    cfg = load_config(name_or_path, overrides)
    model, loss = model_from_config(cfg)
    return model, loss, cfg
