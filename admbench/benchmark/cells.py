"""One cell = method × condition × severity × replicate, scored and written as one JSON file.

A cell file is written atomically (`write_atomic`) only once its metrics exist, so a file present is a finished
cell; it records the fingerprint of everything its result depends on (store content, checkpoint, condition,
level, seed, sequences), and a rerun keeps a cell whose fingerprint matches and recomputes any other.
"""

from __future__ import annotations

import functools
import json
import math
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from admbench import json_io
from admbench.atomic import write_text_atomic
from admbench.benchmark.method_base import Job, Method, Prediction
from admbench.degrade import conditions
from admbench.digests import canonical_json_sha256

CELL_FORMAT = 1
CELLS = "cells"


@dataclass
class Cell:
    method: Method
    replicate: str
    condition: str
    severity: str          #: "-" for clean
    condition_seed: int = 0   #: the condition's draws (noise, dropped points, outage placement); clean: 0

    @property
    def name(self) -> str:
        seed = f" seed {self.condition_seed}" if self.severity != "-" else ""
        return f"{self.method.label} × {self.condition}" + ("" if self.severity == "-" else f"/{self.severity}") + \
            seed + ("" if self.replicate == "-" else f" [{self.replicate}]")

    def path(self, out: Path) -> Path:
        name = self.replicate if self.severity == "-" else f"{self.replicate}-cs{self.condition_seed}"
        return Path(out) / CELLS / self.method.key / self.condition / self.severity / f"{name}.json"


def store_identity(store: Path, sequences: list[str]) -> dict[str, Any]:
    from admbench.store import open_store

    s = open_store(store, verify=False)
    return {q: s[q].attrs.get("content_hash") for q in sequences}


#: The code a cell's numbers depend on (its method, the degradations, the scoring): a cell computed by other code is
#: stale, computed again.
BENCHMARK_CODE = ("models", "windows", "train", "predict", "checkpoints", "config", "configs", "degrade", "geometry",
                  "eval", "benchmark", "baseline", "preprocess/transforms")


@functools.cache
def code_identity() -> dict[str, str]:
    """The admbench version and `admbench.digests.code_digest` of `BENCHMARK_CODE` (once per process)."""
    from admbench import __version__
    from admbench.digests import code_digest

    return {"admbench": __version__, "code": code_digest(BENCHMARK_CODE)[:16]}


def fingerprint(cell: Cell, job: Job, store_id: dict[str, Any]) -> str:
    cond = conditions.get(cell.condition)
    level = cond.level(cell.severity) if cell.severity != "-" else None
    version = {} if cond.version == 1 else {"condition_version": cond.version}   # version 1 is left implicit
    per_cell = cell.method.cell_fingerprint(job)
    if per_cell:
        version["cell_inputs"] = per_cell
    return canonical_json_sha256({"format": CELL_FORMAT, "method": cell.method.key, "replicate": cell.replicate,
                                  "method_inputs": cell.method.fingerprint(cell.replicate),
                                  "condition": cell.condition, "severity": cell.severity, "level": level,
                                  "seed": job.condition_seed, "sequences": job.sequences, "store": store_id,
                                  **code_identity(), **version})[:16]


def read_cell(path: Path, want: str) -> dict[str, Any] | None:
    """The finished cell at ``path`` if its fingerprint is ``want`` (None: absent, unreadable or stale)."""
    try:
        record = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and record.get("fingerprint") == want else None


def _finite(v: Any) -> float | None:
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)


def score(pred: Prediction) -> dict[str, Any]:
    """Pooled and per-sequence metrics through the project's evaluation (`admbench.eval.evaluate`)."""
    from admbench.eval.evaluate import evaluate

    res = evaluate(pred.poses, pred.gt)
    d = res.to_dict()
    pooled = d["pooled"]
    out = {"t_rel_percent": _finite(pooled["kitti_drift"]["t_rel_percent"]),
           "r_rel_deg_per_100m": _finite(pooled["kitti_drift"]["r_rel_deg_per_100m"]),
           "drift_segments": pooled["kitti_drift"]["segments"],
           "ate_raw_m": _finite(pooled["ate_raw_rmse_m"]), "ate_aligned_m": _finite(pooled["ate_aligned_rmse_m"]),
           "rpe_translation_m": _finite(pooled["rpe_translation_rmse_m"]),
           "rpe_rotation_deg": _finite(pooled["rpe_rotation_rmse_deg"])}
    per = {q: {"t_rel_percent": _finite(s["kitti_drift"]["t_rel_percent"]),
               "ate_aligned_m": _finite((s["ate_aligned"] or {}).get("rmse")),
               "ate_raw_m": _finite(s["ate_raw"]["rmse"]), "poses": s["n_poses"]} for q, s in d["sequences"].items()}
    return {"pooled": out, "sequences": per}


def mean_weights(pred: Prediction) -> dict[str, dict[str, float]] | None:
    """Mean router weight per branch and sensor over every predicted step of every sequence."""
    if not pred.weights:
        return None
    out: dict[str, dict[str, float]] = {}
    for branch in next(iter(pred.weights.values())):
        stacked = np.concatenate([w[branch] for w in pred.weights.values()])
        out[branch] = {s: float(np.nanmean(stacked[:, i])) for i, s in enumerate(pred.sensors)}
    return out


def remove_killed_cells_leftovers(out: Path) -> None:
    """What cells killed mid-way leave once their workers are dead: scratch folders (`run_cell`) and atomic-write
    temporaries (`admbench.atomic`), both admbench's own names; finished cells are untouched."""
    cells = Path(out) / CELLS
    for scratch in cells.glob(".scratch-*"):
        shutil.rmtree(scratch, ignore_errors=True)
    for tmp in cells.rglob(".*.tmp"):
        tmp.unlink(missing_ok=True)


def run_cell(cell: Cell, job: Job, want: str, out: Path) -> dict[str, Any]:
    """Predict, score and write one cell; its scratch folder (if the method needs one) is removed after."""
    (Path(out) / CELLS).mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=".scratch-", dir=Path(out) / CELLS))
    job = Job(**{**job.__dict__, "scratch": scratch})
    t0 = time.perf_counter()
    try:
        pred = cell.method.predict(job, cell.replicate)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    seconds = time.perf_counter() - t0
    cond = conditions.get(cell.condition)
    record = {"cell_format": CELL_FORMAT, "fingerprint": want, "method": cell.method.key, "label": cell.method.label,
              "replicate": cell.replicate, "condition": cell.condition, "severity": cell.severity,
              "level": cond.level(cell.severity) if cell.severity != "-" else None, "unit": cond.unit,
              "condition_seed": job.condition_seed, "sequences": job.sequences, "device": str(job.device),
              "frames": int(sum(len(p) for p in pred.poses.values())), "seconds": round(seconds, 3),
              "metrics": score(pred), "router_weights": mean_weights(pred)}
    path = cell.path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(path, json_io.dumps(record, indent=1))
    return record
