"""A prediction's router weights per frame: written as Parquet (and CSV beside it), and plotted along the sequence."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from admbench.predict.stitch import SequencePrediction


def write_router_weights(path: Path, pred: SequencePrediction) -> Path:
    """Per-frame router weights of both branches as Parquet (and CSV beside it)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    cols = {"frame": np.arange(len(pred.poses))}
    for branch, w in pred.weights.items():
        for s, sensor in enumerate(pred.sensors):
            cols[f"{branch}/{sensor}"] = w[:, s]
    table = pa.table(cols)
    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(table, path)
    pacsv.write_csv(table, path.with_suffix(".csv"))
    return path


def plot_router_weights(path: Path, pred: SequencePrediction) -> Path:
    """Router weights along the sequence, one panel per branch (like the paper's Fig. 5): the eval stage's figure."""
    from admbench.eval.plots import plot_router_weights as plot

    weights = {b: {s: w[:, i] for i, s in enumerate(pred.sensors)} for b, w in pred.weights.items()}
    return plot(path, weights, f"ASMoE router weights, sequence {pred.name}")
