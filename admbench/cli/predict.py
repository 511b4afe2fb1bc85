"""`admbench predict`: whole-sequence trajectories and router weights from a checkpoint (or every seed of a run)."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer


def predict_command(
    checkpoint: Path = typer.Argument(..., help="Checkpoint file, a run folder (its 'latest'), or a training seed "
                                      "set (every seed is predicted into OUT/seed-N)."),
    store: Path = typer.Argument(..., help="Store to predict."),
    out: Path = typer.Argument(..., help="Output folder: trajectories/<seq>.txt (KITTI), ground_truth/, "
                               "router_weights/, predict_summary.json (written last: the folder is complete)."),
    sequences: Optional[str] = typer.Option(None, help="Comma-separated sequences (default: all)."),
    plots: bool = typer.Option(True, "--plots/--no-plots", help="Plot router weights along each sequence."),
    checkpoint_name: str = typer.Option("latest", "--checkpoint", help="Of a run folder: latest or best "
                                        "(lowest validation metric, see train.best_metric)."),
    device: str = typer.Option("auto", "--device", help="auto (cuda when available), cpu, cuda, cuda:N."),
    degrade: List[str] = typer.Option([], "--degrade", help="Feed a degraded sensor: SENSOR=KIND[:LEVEL], e.g. "
                                      "rgb=noise:60, lidar=range:10 (repeatable; see admbench.train.degrade)."),
    degrade_span: Optional[int] = typer.Option(None, "--degrade-span", help="Degrade every other span of this "
                                               "many frames instead of the whole sequence."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace the admbench predictions already in OUT "
                                   "(made from another checkpoint or for other sequences); anything else in OUT "
                                   "is never deleted."),
) -> None:
    """Predict trajectories (KITTI format, stitched from windows) and per-frame router weights."""
    from admbench.errors import AdmbenchError
    from admbench.seed_sets import read_seed_set
    from admbench.train.prediction_folder import predict_seed_set
    from admbench.train.run import run_prediction

    if checkpoint_name not in ("latest", "best"):
        raise AdmbenchError(f"--checkpoint {checkpoint_name!r}: use latest or best (or pass a checkpoint file)")
    seqs = None if sequences is None else [s.strip() for s in sequences.split(",") if s.strip()]
    options = dict(sequences=seqs, plots=plots, device=device, which=checkpoint_name, degrade=degrade,
                   degrade_span=degrade_span, overwrite=overwrite)
    if checkpoint.is_dir() and read_seed_set(checkpoint) is not None:
        per_seed = predict_seed_set(checkpoint, [store], out, **options,
                                    on_seed=lambda seed, preds: typer.echo(
                                        f"seed {seed}: {', '.join(f'{p.name} ({len(p.poses)} poses)' for p in preds)}"))
        preds = [p for ps in per_seed.values() for p in ps]
        typer.echo(f"predictions of {len(per_seed)} seeds: {out}  (score: admbench eval {out})")
    else:
        preds = run_prediction(checkpoint, [store], out, **options)
        for p in preds:
            typer.echo(f"{p.name}: {len(p.poses)} poses")
        typer.echo(f"trajectories: {out / 'trajectories'}  (score: admbench eval {out})")
    frames = sum(len(p.poses) - 1 for p in preds)
    seconds = sum(p.seconds for p in preds)
    typer.echo(f"{frames} frames in {seconds:.2f} s ({frames / max(seconds, 1e-9):.1f} frames/s)")


def register(app: typer.Typer) -> None:
    app.command("predict")(predict_command)
