"""Checkpoints that are safe to load and exact to resume.

A checkpoint holds only tensors and plain containers (model and optimiser state, RNG states,
epoch, the resolved config as a YAML string), so it loads with ``torch.load(weights_only=True)``:
no arbitrary object is ever unpickled. Writes go to a temporary file renamed into place, so a
crash never leaves a truncated checkpoint behind; ``latest`` is a one-line text pointer.
"""

from __future__ import annotations

import os
import random
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from admbench.errors import AdmbenchError

CHECKPOINT_FORMAT = 1
LATEST = "latest"


def rng_state() -> dict[str, Any]:
    """Every RNG that training touches, as tensors / plain values."""
    py_version, py_state, py_gauss = random.getstate()
    np_state = np.random.get_state()
    return {
        "torch": torch.get_rng_state(),
        "numpy_keys": torch.from_numpy(np_state[1].astype(np.int64)),
        "numpy_pos": int(np_state[2]),
        "numpy_gauss": [int(np_state[3]), float(np_state[4])],
        "python": torch.tensor(py_state, dtype=torch.int64),
        "python_meta": [int(py_version), py_gauss],
    }


def set_rng_state(state: dict[str, Any]) -> None:
    """Restore what `rng_state` saved."""
    torch.set_rng_state(state["torch"])
    np.random.set_state(("MT19937", state["numpy_keys"].numpy().astype(np.uint32), state["numpy_pos"],
                         state["numpy_gauss"][0], state["numpy_gauss"][1]))
    version, gauss = state["python_meta"]
    random.setstate((version, tuple(int(v) for v in state["python"].tolist()), gauss))


def save_checkpoint(path: Path, *, model: torch.nn.Module, optimizer: torch.optim.Optimizer | None,
                    epoch: int, step: int, config: dict[str, Any], extra: dict[str, Any] | None = None,
                    sampler_state: dict[str, Any] | None = None, inputs: dict[str, Any] | None = None) -> Path:
    """Atomically write a checkpoint and point ``latest`` at it.

    ``inputs`` records what the model was trained on (`sensors`, per-stream `shapes`), so that `predict`
    can refuse a store of another resolution.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": CHECKPOINT_FORMAT,
        "model": model.state_dict(),
        "optimizer": optimizer.state_dict() if optimizer is not None else None,
        "epoch": int(epoch),
        "step": int(step),
        "config_yaml": yaml.safe_dump(config, sort_keys=False),
        "rng": rng_state(),
        "extra": extra or {},
        "sampler": sampler_state or {},
        "inputs": inputs or {},
    }
    tmp = path.with_name(path.name + ".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    latest_tmp = path.parent / (LATEST + ".tmp")
    latest_tmp.write_text(path.name + "\n")
    os.replace(latest_tmp, path.parent / LATEST)
    return path


def resolve_checkpoint(path: Path, which: str = LATEST) -> Path:
    """A checkpoint file, or a run / checkpoints folder whose ``which`` pointer (latest, best) names one."""
    path = Path(path)
    if path.is_dir():
        for folder in (path, path / "checkpoints"):
            pointer = folder / which
            if pointer.is_file():
                return folder / pointer.read_text().strip()
        raise AdmbenchError(f"{path}: no '{which}' checkpoint pointer in this folder or its checkpoints/")
    if not path.is_file():
        raise AdmbenchError(f"{path}: checkpoint not found")
    return path


def load_checkpoint(path: Path) -> dict[str, Any]:
    """Load a checkpoint without unpickling arbitrary objects; refuse foreign or corrupt files clearly."""
    path = resolve_checkpoint(path)
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # pickle.UnpicklingError for unsafe content, RuntimeError for corrupt zips
        raise AdmbenchError(f"{path}: not a loadable admbench checkpoint ({type(exc).__name__}: "
                            f"{str(exc).splitlines()[0][:200]})") from exc
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        raise AdmbenchError(f"{path}: checkpoint format {payload.get('format') if isinstance(payload, dict) else '?'}"
                            f" is not {CHECKPOINT_FORMAT}")
    payload["config"] = yaml.safe_load(payload.pop("config_yaml"))
    payload["path"] = str(path)
    return payload
