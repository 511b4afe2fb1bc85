"""`admbench predict`: whole-sequence trajectories and router weights from a checkpoint (or every seed of a run)."""

from __future__ import annotations

from pathlib import Path

import typer

from admbench.cli.vocabulary import (
    RENAMED_OUT,
    out_option,
    positional_out,
    quiet_option,
    renamed_command,
    seq_alias,
    sequence_alias,
    sequences_option,
)
from admbench.config.options import section_option
from admbench.config.train import TrainConfig

CHECKPOINT_CHOICES = "latest, best, an epoch number (2: epoch_0002.pt) or a checkpoint file"


def predict_command(
    checkpoint: Path = typer.Argument(..., help="Checkpoint file (also the checkpoints/latest, best or best.json "
                                      "pointer), a run folder (its --checkpoint), or a training seed set (every "
                                      "seed is predicted into OUT/seed-N)."),
    store: Path = typer.Argument(..., help="Store to predict."),
    legacy_out: Path | None = positional_out(),
    out: Path = out_option("Output folder: trajectories/<seq>.txt (KITTI), ground_truth/, router_weights/, "
                           "predict_summary.json (written last: the folder is complete)."),
    sequences: list[str] | None = sequences_option("Sequences to predict, comma list (default: all)."),
    seq: list[str] | None = seq_alias(),
    sequence: list[str] | None = sequence_alias(),
    plots: bool = typer.Option(True, "--plots/--no-plots", help="Plot router weights along each sequence."),
    checkpoint_name: str = typer.Option("latest", "--checkpoint", help="Of a run folder: latest, best (lowest "
                                        "validation metric, see train.best_metric), an epoch number (2 is "
                                        "checkpoints/epoch_0002.pt), or a checkpoint file."),
    device: str = section_option(TrainConfig, "device", "--device", more="Where the model predicts."),
    degrade: list[str] = typer.Option([], "--degrade", help="Feed a degraded sensor: SENSOR=KIND[:LEVEL], e.g. "
                                      "rgb=noise:60, lidar=range:10 (repeatable; see admbench.degrade.window)."),
    degrade_span: int | None = typer.Option(None, "--degrade-span", help="Degrade every other span of this "
                                               "many frames instead of the whole sequence."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace the admbench predictions already in OUT "
                                   "(made from another checkpoint or for other sequences); anything else in OUT "
                                   "is never deleted."),
    quiet: bool = quiet_option("No line per predicted sequence (or seed); the summary lines are still printed."),
) -> None:
    """Predict trajectories (KITTI format, stitched from windows) and per-frame router weights."""
    from admbench.cli.vocabulary import wanted_sequences
    from admbench.errors import AdmbenchError
    from admbench.predict.run import run_prediction
    from admbench.predict.seed_set import predict_seed_set
    from admbench.seed_sets import read_seed_set

    which = checkpoint_choice(checkpoint_name, checkpoint)
    seed_set = checkpoint.is_dir() and read_seed_set(checkpoint) is not None
    if isinstance(which, Path):
        if seed_set:
            raise AdmbenchError(f"--checkpoint {checkpoint_name}: a file is one checkpoint; for the seed set "
                                f"{checkpoint} use latest, best or an epoch number")
        checkpoint, which = which, "latest"
    seqs = wanted_sequences(sequences, seq, sequence)
    options = dict(sequences=seqs, plots=plots, device=device, which=which, degrade=degrade,
                   degrade_span=degrade_span, overwrite=overwrite)
    if seed_set:
        per_seed = predict_seed_set(checkpoint, [store], out, **options, on_seed=None if quiet else _seed_line)
        preds = [p for ps in per_seed.values() for p in ps]
        typer.echo(f"predictions of {len(per_seed)} seeds: {out}  (score: admbench eval {out})")
    else:
        preds = run_prediction(checkpoint, [store], out, **options,
                               say=(lambda line: None) if quiet else typer.echo)   # a line per sequence
        typer.echo(f"trajectories: {out / 'trajectories'}  (score: admbench eval {out})")
        if plots:
            n = len(preds)
            typer.echo(f"router weight plots: {out / 'router_weights'} ({n} file{'' if n == 1 else 's'}, <seq>.png)")
    frames = sum(len(p.poses) - 1 for p in preds)
    seconds = sum(p.seconds for p in preds)
    typer.echo(f"{frames} frames in {seconds:.2f} s ({frames / max(seconds, 1e-9):.1f} frames/s)")


def _seed_line(seed: int, preds) -> None:
    typer.echo(f"seed {seed}: {', '.join(f'{p.name} ({len(p.poses)} poses)' for p in preds)}")


def checkpoint_choice(value: str, source: Path) -> str | Path:
    """`--checkpoint` as latest, best, an epoch number (as text) or a file; anything else is one line naming it.

    A file is looked for as given, then in the run folder ``source`` and its checkpoints/ (so `epoch_0002.pt`
    and `checkpoints/best.json` name the run's own files).
    """
    from admbench.checkpoints.files import epoch_number
    from admbench.errors import AdmbenchError

    text = value.strip()
    if text in ("latest", "best"):
        return text
    epoch = epoch_number(text)
    if epoch is not None:
        if epoch < 1:
            raise AdmbenchError(f"--checkpoint {value}: epochs are counted from 1; give {CHECKPOINT_CHOICES}")
        return str(epoch)
    candidates = [Path(value)]
    if source.is_dir():
        candidates += [source / value, source / "checkpoints" / value]
    for path in candidates:
        try:
            if path.is_file():
                return path
        except OSError:   # a name longer than the file system allows
            break
    raise AdmbenchError(f"--checkpoint {value!r}: not a checkpoint file (looked in the current folder"
                        f"{' and ' + str(source) if source.is_dir() else ''}); give {CHECKPOINT_CHOICES}")


def register(app: typer.Typer) -> None:
    app.command("predict", cls=renamed_command(RENAMED_OUT))(predict_command)
