"""Checkpoints that are safe to load and exact to resume.

A checkpoint holds only tensors and plain containers (model and optimiser state, RNG states,
epoch, the resolved config as a YAML string), so it loads with ``torch.load(weights_only=True)``:
no arbitrary object is ever unpickled. Writes go to a temporary file renamed into place, so a
crash never leaves a truncated checkpoint behind; ``latest`` is a one-line text pointer.
"""

from __future__ import annotations

import pickle
import random
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from admbench.atomic import write_atomic, write_text_atomic
from admbench.checkpoints.keeping import BEST
from admbench.disk_full import reporting_disk_full
from admbench.errors import AdmbenchError
from admbench.yaml_io import load_yaml

CHECKPOINT_FORMAT = 1
LATEST = "latest"
_EPOCH_FILE = re.compile(r"^epoch_(\d+)\.pt$")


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
    tmp = path.with_name(path.name + ".tmp")   # named in the full-disk message
    with reporting_disk_full(
            tmp, "a checkpoint", f"the previous checkpoints in {path.parent} are intact; free space and --resume"):
        # on disk before the rename makes it the checkpoint: a power cut leaves old or new, not empty
        write_atomic(path, lambda t: torch.save(payload, t), fsync=True, temp=tmp)
        write_text_atomic(path.parent / LATEST, path.name + "\n")
    return path


def resolve_checkpoint(path: Path, which: str | int = LATEST) -> Path:
    """The checkpoint file that ``path`` names.

    ``path`` is a checkpoint file; a pointer given as a path (`latest`, `best`, or `best.json`, the record
    naming the best checkpoint); or a run (or its checkpoints/) folder, whose ``which`` is taken: `latest`,
    `best`, or an epoch number (``2`` is `epoch_0002.pt`).
    """
    path = Path(path)
    epoch = epoch_number(which)
    if path.is_dir():
        if epoch is not None:
            return _epoch_file(path, epoch)
        if which not in (LATEST, BEST):
            raise AdmbenchError(f"checkpoint {which!r}: not latest, best or an epoch number")
        for folder in (path, path / "checkpoints"):
            pointer = folder / which
            if pointer.is_file():
                return _pointed(pointer)
        raise AdmbenchError(f"{path}: no '{which}' checkpoint pointer in this folder or its checkpoints/")
    if not path.is_file():
        raise AdmbenchError(f"{path}: checkpoint not found")
    if epoch is not None:
        raise AdmbenchError(f"{path}: is a checkpoint file; epoch {epoch} is chosen from a run folder")
    if path.name in (LATEST, BEST):
        return _pointed(path)
    if path.name == f"{BEST}.json":
        return _best_record(path)
    return path


def epoch_number(which: str | int) -> int | None:
    """``which`` as an epoch number (``2``, ``"2"``, ``"0002"``), or None when it is not one."""
    if isinstance(which, bool):
        return None
    if isinstance(which, int):
        return which
    text = str(which).strip()
    return int(text) if text.isascii() and text.isdigit() else None


def _epoch_file(folder: Path, epoch: int) -> Path:
    """The checkpoint of ``epoch`` in a run (or its checkpoints/) folder, as the run named it."""
    found: dict[int, Path] = {}
    for where in (folder, folder / "checkpoints"):
        if where.is_dir():
            for item in where.iterdir():
                match = _EPOCH_FILE.match(item.name)
                if match and item.is_file():
                    found.setdefault(int(match.group(1)), item)
    if epoch in found:
        return found[epoch]
    have = ", ".join(map(str, sorted(found))) or "none"
    raise AdmbenchError(f"{folder}: no checkpoint of epoch {epoch} (epochs kept: {have})")


def _best_record(record: Path) -> Path:
    """The checkpoint `best.json` names (its ``checkpoint`` entry, a file name beside it)."""
    import json

    try:
        name = json.loads(record.read_text(encoding="utf-8"))["checkpoint"]
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError):
        name = None
    if not isinstance(name, str):
        raise AdmbenchError(f"{record}: damaged best-checkpoint record (no 'checkpoint' file name in it)")
    return _named(record, name, name.encode("utf-8", "replace"))


def _pointed(pointer: Path) -> Path:
    """The checkpoint a pointer (one file name in its folder) names; a damaged pointer is an error naming it."""
    raw = pointer.read_bytes()
    try:
        name = raw.decode("utf-8").strip()
    except UnicodeDecodeError:
        name = ""
    return _named(pointer, name, raw)


def _named(pointer: Path, name: str, raw: bytes) -> Path:
    """The file ``name`` beside ``pointer``; a name that is not one file there is an error naming the pointer."""
    if not name or name in (".", "..") or any(c in name for c in "/\\\0\n\r"):
        raise AdmbenchError(f"{pointer}: damaged checkpoint pointer ({raw[:60]!r}); it holds the file name of a "
                            f"checkpoint in {pointer.parent}, e.g. epoch_0001.pt")
    target = pointer.parent / name
    try:
        found = target.is_file()
    except OSError:  # a name longer than the file system allows
        found = False
    if not found:
        raise AdmbenchError(f"{pointer}: names the checkpoint {name!r}, which is not a file in {pointer.parent}")
    return target


def load_checkpoint(path: Path) -> dict[str, Any]:
    """Load a checkpoint without unpickling arbitrary objects; refuse foreign or corrupt files clearly."""
    path = resolve_checkpoint(path)
    if path.stat().st_size == 0:
        raise AdmbenchError(f"{path}: empty checkpoint file (0 bytes; left by a crash or a full disk during its save)")
    _verify_zip(path)
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        raise AdmbenchError(f"{path}: refused: the checkpoint holds objects other than tensors and plain "
                            f"containers{_refused_detail(exc)}; admbench never unpickles such files") from None
    except Exception as exc:  # RuntimeError for corrupt zips, EOFError / others for truncated or foreign files
        raise AdmbenchError(f"{path}: not a loadable admbench checkpoint ({type(exc).__name__}"
                            f"{_first_line(exc)})") from None
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        raise AdmbenchError(f"{path}: checkpoint format {payload.get('format') if isinstance(payload, dict) else '?'}"
                            f" is not {CHECKPOINT_FORMAT}")
    missing = [key for key in _REQUIRED if key not in payload]
    if missing or not isinstance(payload.get("config_yaml"), str):
        raise AdmbenchError(f"{path}: damaged checkpoint (missing {', '.join(missing) or 'config_yaml text'})")
    try:
        payload["config"] = load_yaml(payload.pop("config_yaml"), "config", error=_ConfigText)
    except _ConfigText as exc:
        raise AdmbenchError(f"{path}: damaged checkpoint (its {exc})") from None
    if not isinstance(payload["config"], dict):
        raise AdmbenchError(f"{path}: damaged checkpoint (its config is not a mapping)")
    payload["path"] = str(path)
    return payload


class _ConfigText(AdmbenchError):
    """A checkpoint's config text that `load_yaml` refused (reported as a damaged checkpoint)."""


#: Keys every admbench checkpoint holds.
_REQUIRED = ("model", "config_yaml", "epoch", "step")


def _first_line(exc: BaseException) -> str:
    """': <first non-empty line of the message>' without torch's advice to load unsafely, or ''."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip() and "weights_only" not in line]
    return f": {lines[0][:200]}" if lines else ""


def _refused_detail(exc: BaseException) -> str:
    """The offending global torch names (e.g. ' (unsupported GLOBAL posix.system)'), never its unsafe advice."""
    for line in str(exc).splitlines():
        if "GLOBAL" in line and "weights_only" not in line:
            return f" ({line.strip().removeprefix('Trying to load ').split(' whose ')[0][:160]})"
    return ""


def _verify_zip(path: Path) -> None:
    """Check every record's CRC-32 (torch.load does not), so flipped bytes are refused, never loaded as weights."""
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()
    except Exception as exc:  # noqa: BLE001 - any archive that zipfile cannot walk is not a checkpoint
        raise AdmbenchError(f"{path}: not a loadable admbench checkpoint (not a complete torch zip archive: "
                            f"{str(exc)[:120] or type(exc).__name__})") from None
    if bad is not None:
        raise AdmbenchError(f"{path}: damaged checkpoint (checksum mismatch in its record {bad[:120]}); use an "
                            "earlier checkpoint of the run")
