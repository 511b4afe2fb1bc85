"""What `train --resume` may change in a run part way, and the record of each change in the run folder.

A resumed run continues with its own config. Only what the user names (`--set key=value`, `--epochs`) can
differ from it: the learning rate, the number of epochs and the lr schedule are changes a run can take at an
epoch boundary, so they are applied from the next epoch and appended to `RUN/resume_changes.json`; any other
named key whose value differs (the model, the loss, the data, the seed, ...) is refused with one line naming
the key and both values, because the checkpoint's weights, optimiser state or sample order would no longer
mean what the run's record says. Keys the user did not name are never compared.
"""

from __future__ import annotations

import copy
import json
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from admbench import json_io
from admbench.atomic import write_text_atomic
from admbench.errors import ConfigError

#: Keys a resumed run may change (the lr, the epochs, the lr schedule).
CHANGEABLE = ("train.lr", "train.epochs", "train.schedule", "train.warmup_epochs", "train.min_lr",
              "train.step_epochs", "train.step_gamma")
#: Keys that move a run without changing what it computes: taken, not recorded as changes.
MOVES = ("train.device", "train.checkpoint_every")
#: The record of the changes, in the run folder.
RECORD = "resume_changes.json"
_MISSING = object()


def explicit_changes(cfg: Mapping[str, Any], overrides: Iterable[str], epochs: int | None = None) -> dict[str, Any]:
    """The keys the user named (``--set`` items, ``--epochs``) with the values ``cfg`` holds for them."""
    changes = {}
    for item in overrides:
        key = item.split("=", 1)[0].strip()
        value = _get(cfg, key)
        if value is not _MISSING:
            changes[key] = value
    if epochs is not None:
        changes["train.epochs"] = int(epochs)
    return changes


def apply_changes(run_cfg: Mapping[str, Any], changes: Mapping[str, Any],
                  done_epochs: int) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """``run_cfg`` with the allowed ``changes`` applied, and one record per key that changed.

    A named key whose value differs and is not in `CHANGEABLE` (or `MOVES`) raises `ConfigError`.
    """
    cfg = copy.deepcopy(dict(run_cfg))
    made = []
    for key, value in changes.items():
        old = _get(cfg, key)
        if old == value and old is not _MISSING:
            continue
        shown = "not set" if old is _MISSING else repr(old)
        if key not in CHANGEABLE and key not in MOVES:
            raise ConfigError(f"--resume: {key} is {shown} in the run, given {value!r}; a resumed run may change "
                              f"only {', '.join(CHANGEABLE)} (start a new run, e.g. with --init-from, to change "
                              "anything else)")
        _set(cfg, key, value)
        if key in CHANGEABLE:
            made.append({"key": key, "from": None if old is _MISSING else old, "to": value,
                         "first_epoch": int(done_epochs) + 1})
    if made:
        from admbench.train.config import TrainConfig

        TrainConfig.from_dict(cfg.get("train"))   # a changed value out of range is refused by name
    return cfg, made


def record_changes(run_dir: Path, made: list[dict[str, Any]]) -> Path:
    """Append ``made`` to `RUN/resume_changes.json` (a change repeated after a crash is listed once)."""
    path = Path(run_dir) / RECORD
    listed = read_changes(run_dir)
    stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    for change in made:
        same = [c for c in listed if (c.get("key"), c.get("to"), c.get("first_epoch"))
                == (change["key"], change["to"], change["first_epoch"])]
        if not same:
            listed.append({**change, "time": stamp})
    write_text_atomic(path, json_io.dumps({"resume_changes": listed}, indent=2) + "\n")
    return path


def read_changes(run_dir: Path) -> list[dict[str, Any]]:
    """The changes recorded in a run folder, oldest first ([] without a record or with an unreadable one)."""
    try:
        listed = json.loads((Path(run_dir) / RECORD).read_text(encoding="utf-8")).get("resume_changes")
    except (OSError, ValueError, AttributeError):
        return []
    return [c for c in listed if isinstance(c, dict)] if isinstance(listed, list) else []


def describe(change: Mapping[str, Any]) -> str:
    """One change as `train.lr 0.001 -> 0.0005 from epoch 3`."""
    return f"{change['key']} {change['from']!r} -> {change['to']!r} from epoch {change['first_epoch']}"


def _get(cfg: Mapping[str, Any], key: str) -> Any:
    node: Any = cfg
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return _MISSING
        node = node[part]
    return node


def _set(cfg: dict[str, Any], key: str, value: Any) -> None:
    *sections, name = key.split(".")
    node = cfg
    for part in sections:
        node = node.setdefault(part, {})
    node[name] = value
