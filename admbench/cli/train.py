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
    device: Optional[str] = typer.Option(None, "--device", help="auto, cpu, cuda, cuda:N (overrides train.device; "
                                         "also moves a resumed run). Under torchrun: cuda:LOCAL_RANK."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Train ADM-Fusion (AdamW/SGD, lr schedule, mixed precision, per-epoch validation, best + latest checkpoints,
    TensorBoard, exact --resume; DDP under torchrun)."""
    from admbench.config import load_config
    from admbench.config_types import require_sections
    from admbench.errors import AdmbenchError
    from admbench.train.config import TrainConfig
    from admbench.train.device import resolve_device
    from admbench.train.distributed import distributed_from_env
    from admbench.train.run import run_training

    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    if resume and out is None:
        raise AdmbenchError("--resume needs --out RUN_FOLDER of the run to continue")
    cfg = load_config(config, set_)
    require_sections(cfg, ("train",), config)
    name = Path(config).stem
    run_dir = out or Path("runs") / f"{name}-{datetime.now():%Y%m%d-%H%M%S}"
    spec = device or TrainConfig.from_dict(cfg.get("train")).device
    with distributed_from_env(resolve_device(spec)) as (rank, world):
        result = run_training(cfg, run_dir, stores=store, val_stores=val_store,
                              train_sequences=_split(train_sequences), val_sequences=_split(val_sequences),
                              resume=resume, init_from=init_from, epochs=epochs,
                              progress=not quiet, device=device)
    if rank == 0:
        last = result.history[-1] if result.history else {}
        typer.echo(f"run folder: {result.run_dir}")
        typer.echo(f"last checkpoint: {result.last_checkpoint}")
        if result.best_checkpoint is not None:
            typer.echo(f"best checkpoint: {result.best_checkpoint}")
        if result.ignored_on_resume:
            typer.echo("ignored on --resume (the run's own config was used): " + "; ".join(result.ignored_on_resume))
        if last:
            shown = {k: round(v, 4) if isinstance(v, float) else v for k, v in last.items()}
            typer.echo(f"epoch {last['epoch']}: {shown}")


def register(app: typer.Typer) -> None:
    app.command("train")(train_command)
