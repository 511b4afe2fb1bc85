"""A checkpoint's model, ready to predict, and the check that a store feeds it inputs of the shapes it was
trained on."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from admbench.checkpoints.files import load_checkpoint
from admbench.config.sections import Sections
from admbench.errors import AdmbenchError
from admbench.models.build import model_from_config
from admbench.windows.dataset import WindowDataset


def check_input_shapes(ckpt: dict[str, Any], data: WindowDataset, store_names: str) -> None:
    """Refuse a store whose sensor inputs differ in shape from the ones the checkpoint was trained on."""
    trained = (ckpt.get("inputs") or {}).get("shapes") or {}
    here = data.input_shapes()
    bad = [f"{s}: trained on {tuple(trained[s])}, the store has {tuple(here[s])}"
           for s in here if s in trained and list(trained[s]) != list(here[s])]
    if bad:
        raise AdmbenchError(f"{store_names}: input shapes differ from the checkpoint {ckpt.get('path', '')} "
                            f"({'; '.join(bad)}); preprocess the store at the training resolution")


def load_model(checkpoint: Path) -> tuple[torch.nn.Module, Sections, dict[str, Any]]:
    """Model (on the CPU) with the checkpoint's weights, its config parsed (once), and the checkpoint; a config
    mismatch is a clear error."""
    ckpt = load_checkpoint(checkpoint)
    sections = Sections.from_config(ckpt["config"])
    model, _ = model_from_config(sections)
    try:
        model.load_state_dict(ckpt["model"])
    except RuntimeError as exc:
        raise AdmbenchError(f"{ckpt['path']}: weights do not fit the model its config describes: "
                            f"{str(exc).splitlines()[0]}") from exc
    model.eval()
    return model, sections, ckpt
