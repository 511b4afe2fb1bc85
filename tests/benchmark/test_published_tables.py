"""docs/benchmark.md's published robustness tables are the committed record's, rendered by the committed script, and
the record is what its cells say: every mean, std and n recomputed from the committed cell files."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
RECORD = "docs/records/robustness_long_05"


def _script():
    spec = importlib.util.spec_from_file_location("benchmark_doc_tables", ROOT / "scripts" / "benchmark_doc_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_docs_hold_the_tables_rendered_from_the_committed_record():
    report = json.loads((ROOT / RECORD / "robustness.json").read_text())
    expected = _script().block(f"{RECORD}/robustness.json", report)
    assert expected in (ROOT / "docs" / "benchmark.md").read_text()


def test_the_record_is_its_cells():
    record = ROOT / RECORD
    report = json.loads((record / "robustness.json").read_text())
    files = sorted((record / "cells").rglob("*.json"))
    assert files
    grouped: dict[tuple[str, str], list[float | None]] = {}
    for path in files:
        cell = json.loads(path.read_text())
        key = (cell["method"], f"{cell['condition']}/{cell['severity']}")
        grouped.setdefault(key, []).append(cell["metrics"]["pooled"]["t_rel_percent"])
    assert len(files) == sum(len(v) for v in grouped.values())
    for (method, cell), values in grouped.items():
        agg = report["cells"][method][cell]["t_rel"]
        vals = [v for v in values if v is not None]
        assert agg["n"] == len(vals)
        mean = sum(vals) / len(vals)
        assert agg["mean"] == mean
        if len(vals) > 1:
            assert agg["std"] == math.sqrt(sum((v - mean) ** 2 for v in vals) / (len(vals) - 1))
    # every learned degraded cell is over 3 training seeds x 5 condition seeds; the drive has 800 m segments
    learned = [m for m in report["methods"] if report["learned"][m]]
    assert learned and all(report["cells"][m]["lidar-outage/moderate"]["t_rel"]["n"] == 15 for m in learned)
    assert report["condition_seeds"] == [0, 1, 2, 3, 4]


def test_the_drive_has_segments_of_every_kitti_length():
    """KITTI's protocol scores 100-800 m segments: the record's drive (its ground truth committed beside it) has
    segments of all eight lengths."""
    from admbench.eval.kitti_drift import LENGTHS_M, kitti_drift
    from admbench.eval.trajectory_io import read_kitti

    poses = read_kitti(ROOT / RECORD / "ground_truth" / "05.txt").poses
    rows = kitti_drift(poses, poses).by_length()
    assert sorted(r["length_m"] for r in rows if r["segments"] > 0) == list(LENGTHS_M)
