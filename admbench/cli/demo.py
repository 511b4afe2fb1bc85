"""`admbench demo`: the whole pipeline on an embedded default (synthetic data, tiny model)."""

from __future__ import annotations

from pathlib import Path

import typer


def demo_command(
    out: Path = typer.Argument(Path("demo-out"), help="Output folder for data, stores, runs, tables and plots."),
    quick: bool = typer.Option(False, "--quick", help="An even smaller run (fewer frames and epochs), for smoke "
                               "tests."),
    seed: int = typer.Option(0, "--seed", help="Seed of the synthetic worlds (drives, scenes, sensor noise)."),
    train_seed: int = typer.Option(0, "--train-seed", help="Seed of training (initialisation, window order, "
                                   "augmentation); the demo's spread varies it."),
    device: str | None = typer.Option(None, "--device", help="Training and prediction device: auto, cpu, cuda, "
                                         "cuda:N (default: the config's train.device, auto)."),
) -> None:
    """Synthesise CARLA-Loc and KITTI layouts, preprocess, pretrain + fine-tune tiny ADM-Fusion, predict, write tables.

    Re-running the same command resumes: finished steps are reused.
    """
    from dataclasses import replace

    from admbench.demo import DemoSettings, run_demo

    settings = DemoSettings.quick() if quick else DemoSettings()
    settings = replace(settings, seed=seed, train_seed=train_seed)
    run_demo(out, settings, log=typer.echo, device=device)


def register(app: typer.Typer) -> None:
    app.command("demo")(demo_command)
