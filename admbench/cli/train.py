"""`admbench train`: train ADM-Fusion on one or more stores into a run folder."""

from __future__ import annotations

import logging
from datetime import datetime
from pathlib import Path
from typing import List, Optional

import typer


def _split(value: Optional[str]) -> Optional[list[str]]:
    return None if value is None else [v.strip() for v in value.split(",") if v.strip()]


def train_command(
    config: str = typer.Argument(..., help="Bundled config name (tiny, paper) or a YAML file."),
    store: List[Path] = typer.Option(..., "--store", help="Training store(s); repeat for several."),
    val_store: List[Path] = typer.Option([], "--val-store", help="Validation store(s) (default: the training stores)."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Run folder (default runs/<config>-<time>)."),
    set_: List[str] = typer.Option([], "--set", help="Override a config key: section.key=value (repeatable)."),
    epochs: Optional[int] = typer.Option(None, help="Number of epochs (overrides train.epochs)."),
    train_sequences: Optional[str] = typer.Option(None, help="Comma-separated training sequences "
                                                  "(default: split=train, or all)."),
    val_sequences: Optional[str] = typer.Option(None, help="Comma-separated validation sequences "
                                                "(default: split=test)."),
    resume: bool = typer.Option(False, "--resume", help="Continue the run in --out exactly where it stopped."),
    init_from: Optional[Path] = typer.Option(None, "--init-from", help="Initialise from a checkpoint of another "
                                             "dataset or sensor set (fine-tuning); reports what was loaded."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Train ADM-Fusion (AdamW, per-epoch validation, atomic checkpoints, exact --resume; DDP under torchrun)."""
    from admbench.config import load_config
    from admbench.config_types import require_sections
    from admbench.errors import AdmbenchError
    from admbench.train.distributed import distributed_from_env
    from admbench.train.run import run_training

    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    if resume and out is None:
        raise AdmbenchError("--resume needs --out RUN_FOLDER of the run to continue")
    cfg = load_config(config, set_)
    require_sections(cfg, ("train",), config)
    name = Path(config).stem
    run_dir = out or Path("runs") / f"{name}-{datetime.now():%Y%m%d-%H%M%S}"
    with distributed_from_env() as (rank, world):
        result = run_training(cfg, run_dir, stores=store, val_stores=val_store,
                              train_sequences=_split(train_sequences), val_sequences=_split(val_sequences),
                              resume=resume, init_from=init_from, epochs=epochs,
                              progress=not quiet)
    if rank == 0:
        last = result.history[-1] if result.history else {}
        typer.echo(f"run folder: {result.run_dir}")
        typer.echo(f"last checkpoint: {result.last_checkpoint}")
        if last:
            shown = {k: round(v, 4) if isinstance(v, float) else v for k, v in last.items()}
            typer.echo(f"epoch {last['epoch']}: {shown}")


def register(app: typer.Typer) -> None:
    app.command("train")(train_command)
