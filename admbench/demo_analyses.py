"""What the demo measures once its steps are done: the held-out drift and ATE of the model and the baselines,
the camera's router weight by weather, and the routing experiment's answer, as the dicts `summary.json` holds.

Kept apart from the pipeline (`admbench.demo`) so that scripts re-run an analysis on any prediction folder
(`scripts/routing_by_weather.py`) without the demo's steps.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np


def heldout_results(folders: dict[str, Path], ground_truth: Path, sequences: Sequence[str]) -> dict[str, dict]:
    """Per method (its trajectory folder), the held-out summary (`metrics.HELDOUT_SUMMARY`: pooled drift, mean
    ATE) on ``sequences``."""
    from admbench.eval.evaluate import evaluate
    from admbench.eval.metrics import HELDOUT_SUMMARY, summary
    from admbench.eval.trajectory_io import load_ground_truth, load_predictions

    gt = load_ground_truth(ground_truth)
    return {method: summary(evaluate(load_predictions(folder, list(sequences)), gt), HELDOUT_SUMMARY)
            for method, folder in folders.items()}


def log_undefined_drift(results: dict[str, dict], log: Callable[[str], None]) -> None:
    """Say why t_rel / r_rel are nan when no held-out drive has a 100 m segment (e.g. ``--quick``)."""
    if results and not any(r.get("drift_segments") for r in results.values()):
        log("      t_rel / r_rel are undefined (nan here, null in summary.json, -- in the tables): KITTI drift is "
            "measured over 100-800 m segments and no held-out drive is 100 m long; ATE is measured")


def routing_by_condition(folder: Path, sequences: list[str], sensor: str = "rgb") -> dict[str, dict[str, float]]:
    """Mean router weight of ``sensor`` per weather over the given CARLA-Loc sequences, per branch.

    Weather changes only the cameras (as in CARLA-Loc), so the camera is the sensor whose weight
    fog and night should lower."""
    import pyarrow.parquet as pq

    out: dict[str, dict[str, float]] = {}
    tables = {q: pq.read_table((folder / q).with_suffix(".parquet")) for q in sequences}
    for branch in ("translation", "rotation"):
        by_weather: dict[str, list[np.ndarray]] = {}
        for q, table in tables.items():
            column = f"{branch}/{sensor}"
            if column not in table.column_names:
                continue
            weather = q.split("/")[1] if q.count("/") == 2 else q
            by_weather.setdefault(weather, []).append(table.column(column).to_numpy()[1:])
        out[branch] = {w: float(np.mean(np.concatenate(v))) for w, v in sorted(by_weather.items())}
    return out


def summarise_routing(experiment: dict, settings, plot: Path, record: Path) -> dict:
    """The routing experiment's answer: the degraded sensor's weight on the degraded steps, clean vs degraded, for
    the degradation-trained model (and the demo's clean-trained one), and the drift of every prediction.

    ``plot``: where the demo keeps the experiment's figure; ``record``: the experiment's routing.json."""
    s, models = settings, experiment["models"]
    return {"degradation": s.degrade, "sensor": experiment["headline"]["sensor"], "span_frames": s.degrade_span,
            "trained_with": {"degrade": s.degrade, "degrade_prob": s.degrade_prob, "epochs": s.routing_epochs,
                             "init_from": "the clean fine-tuned model"}, "plot": str(plot),
            "weights": models["degradation-trained"]["weights"],
            "weights_clean_trained": models["clean-trained"]["weights"],
            "drift": models["degradation-trained"]["drift"],
            "drift_clean_trained": models["clean-trained"]["drift"],
            "t_rel_gap_percent": experiment["headline"]["t_rel_gap_percent"],
            "experiment": str(record)}
