"""Build the model and its loss from a config file (bundled name like `tiny`, or a path)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

from admbench.config import load_config
from admbench.errors import ConfigError
from admbench.models.losses import ADMFusionLoss
from admbench.models.model import ADMFusion


def model_from_config(cfg: dict[str, Any]) -> tuple[ADMFusion, ADMFusionLoss]:
    """(model, loss) from a loaded config dict with `model:` and `loss:` sections."""
    if "model" not in cfg:
        raise ConfigError("config has no 'model:' section")
    return ADMFusion(cfg["model"] or {}), ADMFusionLoss.from_config(cfg.get("loss") or {})


def build_model(name_or_path: str | Path, overrides: Iterable[str] = ()) -> tuple[ADMFusion, ADMFusionLoss, dict]:
    """Load a config via `admbench.config.load_config` and build (model, loss, resolved config)."""
    cfg = load_config(name_or_path, overrides)
    model, loss = model_from_config(cfg)
    return model, loss, cfg
