"""`admbench demo`: the whole pipeline on an embedded default (synthetic data, tiny model)."""

from __future__ import annotations

from pathlib import Path

import typer

from admbench.cli.vocabulary import RENAMED_OUT, out_option, positional_out, quiet_option, renamed_command
from admbench.config.options import section_option
from admbench.config.train import TrainConfig


def demo_command(
    legacy_out: Path | None = positional_out(),
    out: Path = out_option("Output folder for data, stores, runs, tables and plots.", default=Path("demo-out")),
    quick: bool = typer.Option(False, "--quick", help="An even smaller run (fewer frames and epochs), for smoke "
                               "tests."),
    seed: int = typer.Option(0, "--seed", help="Seed of the synthetic worlds (drives, scenes, sensor noise)."),
    train_seed: int = typer.Option(0, "--train-seed", help="Seed of training (initialisation, window order, "
                                   "augmentation); the demo's spread varies it."),
    device: str = section_option(TrainConfig, "device", "--device", more="Where the demo trains and predicts."),
    quiet: bool = quiet_option("No step lines; only where the tables, plots and summary are, at the end."),
) -> None:
    """Synthesise CARLA-Loc and KITTI layouts, preprocess, pretrain + fine-tune tiny ADM-Fusion, predict, write tables.

    Re-running the same command resumes: finished steps are reused.
    """
    from dataclasses import replace

    from admbench.demo import DemoSettings, run_demo

    settings = DemoSettings.quick() if quick else DemoSettings()
    settings = replace(settings, seed=seed, train_seed=train_seed)
    run_demo(out, settings, log=(lambda line: None) if quiet else typer.echo, device=device)
    if quiet:
        typer.echo(f"tables: {out / 'tables'}   plots: {out / 'plots'}   summary: {out / 'summary.json'}")


def register(app: typer.Typer) -> None:
    app.command("demo", cls=renamed_command(RENAMED_OUT))(demo_command)
