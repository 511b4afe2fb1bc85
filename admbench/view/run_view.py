"""Which predictions belong to a run: the newest prediction folder made from one of its checkpoints.

A run folder does not list its predictions; each prediction folder's completion record names the checkpoint
it used. So the tree around the run (from the folder two above it, a few levels down; stores, checkpoint
folders and hidden folders not entered) is searched for records whose checkpoint lies inside the run: that
finds `preds/` beside `runs/kitti` and the demo's `predictions/` beside its `runs/`.
"""

from __future__ import annotations

import json
from pathlib import Path

from admbench.ownership import is_store

#: Levels below the run's grandparent searched for prediction folders.
SEARCH_DEPTH = 3
#: Folders never entered: a run's own bulky outputs.
SKIP = {"checkpoints", "tensorboard", "__pycache__", ".git"}


def _candidates(root: Path, depth: int):
    if depth < 0 or not root.is_dir() or root.name in SKIP or root.name.startswith(".") or root.is_symlink() \
            or is_store(root):
        return
    if (root / "predict_summary.json").is_file():
        yield root
    try:
        children = sorted(p for p in root.iterdir() if p.is_dir())
    except OSError:
        return
    for child in children:
        yield from _candidates(child, depth - 1)


def _checkpoint_of(folder: Path) -> Path | None:
    try:
        record = json.loads((folder / "predict_summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    ident = record.get("checkpoint_identity") if isinstance(record, dict) else None
    path = (ident or {}).get("path") if isinstance(ident, dict) else None
    path = path or (record.get("checkpoint") if isinstance(record, dict) else None)
    return Path(path) if isinstance(path, str) else None


def latest_predictions(run: Path) -> Path | None:
    """The most recently completed prediction folder made from a checkpoint of ``run`` (None when none is found)."""
    run = Path(run).resolve()
    found = []
    for folder in _candidates(run.parent.parent, SEARCH_DEPTH):
        checkpoint = _checkpoint_of(folder)
        if checkpoint is not None and run in checkpoint.resolve().parents:
            found.append(((folder / "predict_summary.json").stat().st_mtime, str(folder), folder))
    return max(found)[2] if found else None
