"""Build the model and its loss from a config file (bundled name like `tiny`, or a path)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from admbench.config import load_sections
from admbench.config.sections import Sections
from admbench.models.losses import ADMFusionLoss
from admbench.models.model import ADMFusion


def model_from_config(sections: Sections) -> tuple[ADMFusion, ADMFusionLoss]:
    """(model, loss) from the typed sections (`admbench.config.load_sections`; a checkpoint's config: parsed
    once with `Sections.from_config`)."""
    if not isinstance(sections, Sections):
        raise TypeError(f"model_from_config takes the typed Sections of a config, got {type(sections).__name__}")
    return ADMFusion(sections.model), ADMFusionLoss.from_config(sections.loss)


def build_model(name_or_path: str | Path,
                overrides: Iterable[str] = ()) -> tuple[ADMFusion, ADMFusionLoss, Sections]:
    """Load a config via `admbench.config.load_sections` and build (model, loss, its sections)."""
    sections = load_sections(name_or_path, overrides)
    model, loss = model_from_config(sections)
    return model, loss, sections
