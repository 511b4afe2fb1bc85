"""The training runs under a folder, one line each, and two runs side by side (`admbench runs`).

A run folder is recognised by its ownership marker (kind ``run``) and a seed set by kind ``seed-set``, whose
seeds are listed under it; stores, prediction folders and other marked outputs are not entered. Everything
shown is read from the files training writes as it goes (the marker, `config.yaml`, `metrics.jsonl`,
`checkpoints/best.json`), so an unfinished or running run is listed as far as it got.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from admbench.errors import AdmbenchError
from admbench.ownership import output_kind, read_marker
from admbench.train.run_folder import RUN, SEED_SET

#: How deep below the listed folder run folders are looked for.
MAX_DEPTH = 8


@dataclass
class RunSummary:
    """What one run folder says about itself."""

    path: Path
    config_name: str | None
    config: dict[str, Any]
    epochs_done: int
    epochs_planned: int | None
    best: dict[str, Any] | None        #: best.json: metric, value, epoch, checkpoint
    device: str | None                 #: the device of the last epoch (else the config's setting)
    wall_seconds: float | None         #: training + validation time over the epochs that recorded it
    last: dict[str, Any] = field(default_factory=dict)   #: the last metrics row

    @property
    def sensors(self) -> str:
        value = (self.config.get("model") or {}).get("sensors")
        if isinstance(value, (list, tuple)):
            return "+".join(map(str, value))
        return str(value) if value is not None else "?"


@dataclass
class SeedSetSummary:
    """A seed set and the runs of its seeds."""

    path: Path
    config_name: str | None
    seeds: list[int]
    complete: list[int]
    runs: list[RunSummary]


def find_runs(root: str | Path) -> list[RunSummary | SeedSetSummary]:
    """Every run folder and seed set at or under ``root``, in path order."""
    root = Path(root)
    if not root.is_dir():
        raise AdmbenchError(f"{root}: not a folder (give a folder holding run folders, e.g. runs/)")
    return list(_walk(root, 0))


def run_kind(folder: Path) -> str | None:
    """The folder's marker kind; a run written before markers existed (config.yaml and checkpoints/latest, no
    marker: it gets one on its next --resume) reads as a run, for listing and comparing only."""
    kind = output_kind(folder)
    if kind is None and read_marker(folder) is None and (folder / "config.yaml").is_file() \
            and (folder / "checkpoints" / "latest").is_file():
        return RUN
    return kind


def _walk(folder: Path, depth: int):
    kind = run_kind(folder)
    if kind == RUN:
        yield summarise_run(folder)
        return
    if kind == SEED_SET:
        yield summarise_seed_set(folder)
        return
    if kind is not None or depth >= MAX_DEPTH:   # a store, predictions, synthetic data: nothing to list inside
        return
    try:
        children = sorted(p for p in folder.iterdir()
                          if p.is_dir() and not p.is_symlink() and not p.name.startswith("."))
    except OSError:
        return
    for child in children:
        yield from _walk(child, depth + 1)


def summarise_run(path: str | Path) -> RunSummary:
    """A run folder's config name, config, epochs, best checkpoint, device and wall time."""
    path = Path(path)
    marker = read_marker(path) or {}
    config = _read_config(path)
    rows = _read_rows(path / "metrics.jsonl")
    planned = (config.get("train") or {}).get("epochs")
    seconds = [r["epoch_seconds"] for r in rows if isinstance(r.get("epoch_seconds"), (int, float))]
    last = rows[-1] if rows else {}
    device = last.get("device") or (config.get("train") or {}).get("device")
    return RunSummary(path=path, config_name=marker.get("config"), config=config,
                      epochs_done=max((r["epoch"] for r in rows), default=0),
                      epochs_planned=planned if isinstance(planned, int) else None, best=_read_best(path),
                      device=str(device) if device is not None else None,
                      wall_seconds=sum(seconds) if seconds else None, last=last)


def summarise_seed_set(path: str | Path) -> SeedSetSummary:
    """A seed set's seeds (asked for and finished) and a summary of each seed's run folder."""
    from admbench.seed_sets import read_seed_set, seed_folder

    path = Path(path)
    record = read_seed_set(path) or {}
    seeds = [s for s in record.get("seeds", []) if isinstance(s, int)]
    runs = [summarise_run(seed_folder(path, s)) for s in seeds if output_kind(seed_folder(path, s)) == RUN]
    return SeedSetSummary(path=path, config_name=record.get("config") or None, seeds=seeds,
                          complete=[s for s in record.get("complete", []) if isinstance(s, int)], runs=runs)


def _read_config(run: Path) -> dict[str, Any]:
    from admbench.yaml_io import load_yaml

    try:
        cfg = load_yaml((run / "config.yaml").read_text(encoding="utf-8"), str(run / "config.yaml"))
    except (OSError, UnicodeDecodeError, AdmbenchError):
        return {}
    return cfg if isinstance(cfg, dict) else {}


def _read_rows(path: Path) -> list[dict[str, Any]]:
    """The readable rows of metrics.jsonl, one per epoch (a torn or damaged line is skipped)."""
    by_epoch: dict[int, dict[str, Any]] = {}
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return []
    for line in lines:
        try:
            row = json.loads(line)
        except ValueError:
            continue
        epoch = row.get("epoch") if isinstance(row, dict) else None
        if isinstance(epoch, int) and not isinstance(epoch, bool) and epoch >= 1:
            by_epoch[epoch] = row
    return [by_epoch[e] for e in sorted(by_epoch)]


def _read_best(run: Path) -> dict[str, Any] | None:
    try:
        state = json.loads((run / "checkpoints" / "best.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return {k: state.get(k) for k in ("metric", "value", "epoch", "checkpoint")} if isinstance(state, dict) else None


# -- text --------------------------------------------------------------------------------------------------

HEADER = ("run", "config", "sensors", "epochs", "best", "device", "wall time")


def listing_lines(entries: list[RunSummary | SeedSetSummary]) -> list[str]:
    """An aligned table, one line per run; a seed set's line is followed by its seeds' runs, indented."""
    rows: list[tuple[str, ...]] = []
    for entry in entries:
        name = str(entry.path)   # as found under ``root``: a path the other commands take
        if isinstance(entry, SeedSetSummary):
            done = ",".join(map(str, entry.complete)) or "none"
            rows.append((f"{name} (seed set: seeds {','.join(map(str, entry.seeds))}; finished {done})",
                         entry.config_name or "?", "", "", "", "", ""))
            rows += [_cells(run, "  " + run.path.name) for run in entry.runs]
        else:
            rows.append(_cells(entry, name))
    return _aligned([HEADER, *rows])


def _cells(run: RunSummary, name: str) -> tuple[str, ...]:
    planned = run.epochs_planned if run.epochs_planned is not None else "?"
    best = "-"
    if run.best and run.best.get("metric"):
        best = f"{run.best['metric']} {_number(run.best.get('value'))} (epoch {run.best.get('epoch')})"
    return (name, run.config_name or "?", run.sensors, f"{run.epochs_done}/{planned}", best, run.device or "?",
            _duration(run.wall_seconds))


def _aligned(rows: list[tuple[str, ...]]) -> list[str]:
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return ["  ".join(cell.ljust(w) for cell, w in zip(r, widths)).rstrip() for r in rows]


def _number(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return "-" if value is None else str(value)
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _duration(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    if seconds < 120:
        return f"{seconds:.1f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.2f} h"


# -- two runs side by side ---------------------------------------------------------------------------------

def compare_runs(a: str | Path, b: str | Path) -> dict[str, list[tuple[str, Any, Any]]]:
    """``config``: the dotted config keys whose values differ; ``metrics``: the summary and the last epoch's
    loss, lr and validation metrics of both runs (a key one run lacks is None there)."""
    runs = [_one_run(Path(p)) for p in (a, b)]
    flat = [_flatten(r.config) for r in runs]
    config = [(k, flat[0].get(k), flat[1].get(k)) for k in sorted(set(flat[0]) | set(flat[1]))
              if flat[0].get(k, _ABSENT) != flat[1].get(k, _ABSENT)]
    metrics: list[tuple[str, Any, Any]] = [
        ("config name", runs[0].config_name, runs[1].config_name),
        ("epochs", *(f"{r.epochs_done}/{r.epochs_planned if r.epochs_planned is not None else '?'}" for r in runs)),
        ("best metric", *((r.best or {}).get("metric") for r in runs)),
        ("best value", *((r.best or {}).get("value") for r in runs)),
        ("best epoch", *((r.best or {}).get("epoch") for r in runs)),
        ("device", runs[0].device, runs[1].device),
        ("wall time", *(_duration(r.wall_seconds) for r in runs)),
    ]
    keys = [k for k in {**runs[0].last, **runs[1].last} if _shown_metric(k)]
    metrics += [(f"last epoch {k}", runs[0].last.get(k), runs[1].last.get(k)) for k in keys]
    return {"runs": [("run", str(runs[0].path), str(runs[1].path))], "config": config, "metrics": metrics}


_ABSENT = object()


def _shown_metric(key: str) -> bool:
    return key in ("loss", "lr", "samples_per_s") or key.startswith(("loss/", "val/"))


def _one_run(path: Path) -> RunSummary:
    kind = run_kind(path) if path.is_dir() else None
    if kind == SEED_SET:
        raise AdmbenchError(f"{path}: is a seed set; compare two runs, e.g. {path / 'seed-0'}")
    if kind != RUN:
        raise AdmbenchError(f"{path}: not an admbench run folder (no admbench_output.json of kind 'run')")
    return summarise_run(path)


def _flatten(cfg: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in cfg.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and value:
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


def comparison_lines(result: dict[str, list[tuple[str, Any, Any]]]) -> list[str]:
    """The comparison as text: the runs, the config keys that differ, the metrics side by side."""
    def cell(value: Any) -> str:
        if isinstance(value, (list, dict)):
            return json.dumps(value)
        return "-" if value is None else _number(value)

    head = [("", "A", "B"), *[(k, str(va), str(vb)) for k, va, vb in result["runs"]]]
    lines = _aligned(head)
    diff = result["config"]
    lines += ["", f"config: {len(diff)} key(s) differ" if diff else "config: the same"]
    if diff:
        table = [("key", "A", "B"), *[(k, cell(va), cell(vb)) for k, va, vb in diff]]
        lines += ["  " + line for line in _aligned(table)]
    table = [("", "A", "B"), *[(k, cell(va), cell(vb)) for k, va, vb in result["metrics"]]]
    lines += ["", "metrics:", *["  " + line for line in _aligned(table)]]
    return lines
