"""`admbench view SOURCE`: a store, prediction folder or run as a rerun recording (an .rrd file, or a live viewer)."""

from __future__ import annotations

from pathlib import Path

import typer

from admbench.cli.vocabulary import seq_alias, sequence_alias, sequences_option


def view_command(
    source: Path = typer.Argument(..., help="A store (admbench preprocess), a prediction folder (admbench predict) "
                                  "or a run folder (its newest predictions, found beside it)."),
    sequences: list[str] | None = sequences_option("Sequences to record, comma list (default: the first)."),
    seq: list[str] | None = seq_alias(),
    sequence: list[str] | None = sequence_alias(),
    out: Path | None = typer.Option(None, "--out", "-o", help="The .rrd file to write (default view.rrd; with "
                                       "--spawn none unless given). Open it with `rerun view.rrd`."),
    spawn: bool = typer.Option(False, "--spawn", help="Open the rerun viewer and stream to it (needs a display)."),
    every: int = typer.Option(1, "--every", min=1, help="Record every N-th frame (trajectories stay whole)."),
    max_points: int = typer.Option(20000, "--max-points", min=1, help="At most this many LiDAR points per frame."),
    store: Path | None = typer.Option(None, "--store", help="The store to show the sensors from (default: the "
                                         "one the predictions were made from)."),
) -> None:
    """Record LiDAR points (placed by the ground-truth pose), camera frames, radar grid, trajectories, router
    weights and per-frame errors on one frame timeline, for the rerun viewer."""
    from admbench.cli.vocabulary import wanted_sequences
    from admbench.view import record_view

    summary = record_view(source, out, sequences=wanted_sequences(sequences, seq, sequence), every=every,
                          max_points=max_points, spawn=spawn, store=store, echo=typer.echo)
    for note in summary.notes:
        typer.echo(f"note: {note}", err=True)
    if summary.out is not None:
        typer.echo(f"wrote {summary.out}  (open it with: rerun {summary.out})")


def register(app: typer.Typer) -> None:
    app.command("view")(view_command)
