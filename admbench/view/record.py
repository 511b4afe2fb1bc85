"""`record_view`: a store, prediction folder or run into one rerun recording (an .rrd file or a live viewer).

The file is written under a temporary name and renamed when complete, so a stopped run never leaves a
truncated `view.rrd` looking finished. Sequences default to the first one (a recording shows one drive well;
`sequences` adds more, each under its own entity path).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from admbench.view.sdk import ViewerError, open_recording
from admbench.view.source import classify

#: The output name when none is given.
DEFAULT_OUT = Path("view.rrd")


@dataclass
class ViewSummary:
    """What was recorded: where, which sequences and how many frames of each, and anything left out."""

    out: Path | None
    kind: str
    predictions: Path | None
    store: Path | None
    frames: dict[str, int] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def entity_prefix(rr, sequence: str) -> str:
    """The entity path of a sequence (`Town05/FoggyNoon/dynamic` nests, each part escaped)."""
    escape = getattr(rr, "escape_entity_path_part", lambda part: part)
    return "/".join(escape(part) for part in sequence.split("/") if part)


def _check_out(out: Path) -> Path:
    if out.suffix != ".rrd":
        raise ViewerError(f"{out}: the recording is an .rrd file; name it e.g. view.rrd")
    if out.is_dir():
        raise ViewerError(f"{out}: is a folder; give a file name such as {out / 'view.rrd'}")
    out.parent.mkdir(parents=True, exist_ok=True)
    return out


def _choose(available: list[str], wanted: Sequence[str] | None, where: Path) -> list[str]:
    if not available:
        raise ViewerError(f"{where}: holds no sequence")
    if not wanted:
        return available[:1]
    missing = [s for s in wanted if s not in available]
    if missing:
        raise ViewerError(f"{where}: no sequence {', '.join(missing)}; it has {', '.join(available)}")
    return list(wanted)


def record_view(source: Path, out: Path | None = None, *, sequences: Sequence[str] | None = None, every: int = 1,
                max_points: int | None = 20000, spawn: bool = False, store: Path | None = None,
                echo: Callable[[str], None] = lambda line: None) -> ViewSummary:
    """Record ``source`` into ``out`` (default view.rrd unless ``spawn``) and/or a spawned viewer."""
    from admbench.store import open_store
    from admbench.view.prediction_view import log_prediction, open_prediction_folder
    from admbench.view.store_view import log_store_sequence, log_world

    if every < 1:
        raise ViewerError(f"--every {every}: must be 1 or more")
    if max_points is not None and max_points < 1:
        raise ViewerError(f"--max-points {max_points}: must be 1 or more")
    found = classify(Path(source), Path(store) if store is not None else None)
    preds = open_prediction_folder(found.predictions) if found.predictions is not None else None
    summary = ViewSummary(None, found.kind, found.predictions, found.store)
    if found.kind == "run" and found.predictions is not None:   # which of the run's predictions is shown
        echo(f"{source}: showing its newest prediction folder, {found.predictions}")
    opened = None
    if found.store is not None:
        if Path(found.store).exists():
            opened = open_store(found.store)
        elif preds is not None:
            summary.notes.append(f"store {found.store} not found: sensors not shown (pass --store STORE)")
        else:
            raise ViewerError(f"{found.store}: no such store")
    chosen = _choose(preds.sequences if preds is not None else opened.sequences(), sequences,
                     found.predictions or found.store)
    out = None if out is None and spawn else _check_out(Path(out or DEFAULT_OUT))
    partial = None if out is None else out.with_name(f".{out.name}.partial.rrd")
    rec = open_recording(partial, spawn, Path(source).name)
    try:
        for name in chosen:
            prefix = entity_prefix(rec.rr, name)
            if preds is not None and opened is None:
                store_path = preds.store_for(name)
                view_store = open_store(store_path) if store_path is not None and store_path.exists() else None
                if view_store is None and not summary.notes:
                    summary.notes.append(f"{preds.path}: the store it was predicted from is not found: sensors "
                                         "not shown (pass --store STORE)")
            else:
                view_store = opened
            times = None
            if view_store is not None and name in view_store.sequences():
                logged = log_store_sequence(rec, prefix, view_store, name, every=every, max_points=max_points)
                summary.notes.extend(logged.notes)
                summary.frames[name] = len(logged.frames)
                times = view_store[name].read("time") if "time" in view_store[name] else None
            elif view_store is not None:
                summary.notes.append(f"{view_store.path}: no sequence {name}: sensors not shown")
            if preds is not None:
                if name not in summary.frames:
                    log_world(rec, prefix, view_store.attrs.get("dataset") if view_store else None)
                poses = log_prediction(rec, prefix, preds, name, times=times, every=every,
                                       ground_truth=name not in summary.frames)
                summary.frames.setdefault(name, len(range(0, poses, every)))
            echo(f"{name}: {summary.frames[name]} frames")
        rec.close()
        if partial is not None:
            os.replace(partial, out)
            summary.out = out
    finally:
        if partial is not None and partial.exists():
            partial.unlink()
    return summary
