"""`admbench train`: train ADM-Fusion on one or more stores into a run folder."""

from __future__ import annotations

import logging
from datetime import datetime
from pathlib import Path

import typer

from admbench.cli.vocabulary import progress_alias, quiet_option, show_progress, split_option
from admbench.config.options import section_option
from admbench.config.train import TrainConfig


def train_command(
    config: str = typer.Argument(..., help="Bundled config name (tiny, paper) or a YAML file."),
    store: list[Path] = typer.Option(..., "--store", help="Training store(s); repeat for several."),
    val_store: list[Path] = typer.Option([], "--val-store", help="Validation store(s): all their sequences "
                                         "(default: held-in validation on the training stores)."),
    out: Path | None = typer.Option(None, "--out", "-o", help="Run folder (default runs/<config>-<time>)."),
    set_: list[str] = typer.Option([], "--set", help="Override a config key: section.key=value (repeatable)."),
    epochs: int | None = section_option(TrainConfig, "epochs", "--epochs", override=True),
    train_sequences: str | None = typer.Option(None, help="Comma-separated training sequences "
                                                  "(default: split=train, or all)."),
    val_sequences: str | None = typer.Option(None, help="Comma-separated validation sequences, whole "
                                                "(default: held in, the last train.val_fraction of every training "
                                                "sequence; '' for none). Never the test drives by default."),
    resume: bool = typer.Option(False, "--resume", help="Continue the run in --out where it stopped, with its own "
                                "config; --epochs and --set train.lr / the lr schedule change it from the next "
                                "epoch (recorded), other changed --set keys are refused (with --seeds: resume the "
                                "unfinished seeds, skip the finished ones)."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace the admbench run (or seed set) in --out: "
                                   "checkpoints, metrics, TensorBoard events, config. Refuses any other folder."),
    seeds: str | None = typer.Option(None, "--seeds", help="Train one run per seed into --out/seed-N "
                                        "(e.g. 0,1,2 or 0-4), indexed by --out/seeds.json with the aggregate."),
    init_from: Path | None = typer.Option(None, "--init-from", help="Initialise from a checkpoint of another "
                                             "dataset or sensor set (fine-tuning); reports what was loaded."),
    device: str | None = section_option(TrainConfig, "device", "--device", override=True,
                                           more="Also moves a resumed run. Under torchrun: cuda:LOCAL_RANK."),
    quiet: bool = quiet_option("No progress bar (a line per epoch is still logged)."),
    progress: bool | None = progress_alias(),
) -> None:
    """Train ADM-Fusion (AdamW/SGD, lr schedule, mixed precision, per-epoch validation, best + latest checkpoints,
    TensorBoard, exact --resume, --seeds; DDP under torchrun). An existing --out needs --resume or --overwrite."""
    from admbench.config import load_sections
    from admbench.device import resolve_device
    from admbench.train.distributed import distributed_from_env
    from admbench.train.request import TrainingRequest
    from admbench.train.run import run_training

    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    seed_list = _checked_options(out, resume, overwrite, seeds, set_)
    # complete: every section, the file's values over the typed defaults; parsed once, handed down as it is
    sections = load_sections(config, set_)
    name = Path(config).stem
    run_dir = out or Path("runs") / f"{name}-{datetime.now():%Y%m%d-%H%M%S}"
    on_device = resolve_device(device if device is not None else sections.train.device)
    from admbench.train.resume_changes import explicit_changes

    request = TrainingRequest(run_dir=run_dir, stores=store, val_stores=val_store,
                              train_sequences=split_option(train_sequences),
                              val_sequences=split_option(val_sequences), resume=resume, overwrite=overwrite,
                              init_from=init_from, epochs=epochs, device=device, resolved_device=on_device,
                              progress=show_progress(quiet, progress), config_name=name,
                              changes=explicit_changes(sections.to_dict(), set_) if resume else None)
    with distributed_from_env(on_device) as (rank, world):
        if seed_list is not None:   # each seed's sections differ in train.seed only
            from admbench.train.seeds import train_seeds

            record = train_seeds(sections, request, seed_list,
                                 on_seed=lambda seed, res: typer.echo(f"seed {seed}: {_seed_line(res)}"))
        else:
            result = run_training(sections, request)
    if rank == 0 and seed_list is not None:
        _print_seed_set(run_dir, record)
        return
    if rank == 0:
        _print_run(result)


def _checked_options(out: Path | None, resume: bool, overwrite: bool, seeds: str | None,
                     set_: list[str]) -> list[int] | None:
    """Refuse option combinations that cannot work, before any config is read; the --seeds list (None without)."""
    from admbench.errors import AdmbenchError

    if resume and out is None:
        raise AdmbenchError("--resume needs --out RUN_FOLDER of the run to continue")
    if resume and overwrite:
        raise AdmbenchError("--resume and --overwrite exclude each other: resume continues the run in --out, "
                            "overwrite replaces it")
    if seeds is None:
        return None
    from admbench.seed_sets import parse_seeds

    seed_list = parse_seeds(seeds)
    given = [s for s in set_ if s.split("=", 1)[0].strip() == "train.seed"]
    if given:
        raise AdmbenchError(f"--seeds sets train.seed for each run; drop --set {given[0]}")
    return seed_list


def _print_run(result) -> None:
    """One run's folder, checkpoints, what --resume changed, and its last epoch."""
    last = result.history[-1] if result.history else {}
    typer.echo(f"run folder: {result.run_dir}")
    typer.echo(f"last checkpoint: {result.last_checkpoint}")
    if result.best_checkpoint is not None:
        typer.echo(f"best checkpoint: {result.best_checkpoint}")
    if result.resume_changes:
        from admbench.train.resume_changes import RECORD, describe

        typer.echo(f"changed on --resume (recorded in {RECORD}): "
                   + "; ".join(describe(c) for c in result.resume_changes))
    if last:
        from admbench.train.epoch_summary import describe_epoch

        typer.echo(f"last {describe_epoch(last, detail=True)} (every epoch: {result.run_dir / 'metrics.jsonl'})")


def _fmt(value) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _seed_line(res: dict) -> str:
    """One seed's result: its last epoch's loss and validation metrics, and its best checkpoint."""
    last = res.get("last") or {}
    parts = [f"epoch {last.get('epoch', '?')}"]
    parts += [f"{k} {_fmt(v)}" for k, v in last.items()
              if (k == "loss" or k.startswith("val/")) and k != "val/drift_segments"]
    best = res.get("best")
    if best and best.get("metric"):
        parts.append(f"best {best['metric']} {_fmt(best['value'])} at epoch {best['epoch']}")
    return ", ".join(parts) + f"  [{res.get('folder', '')}]"


def _print_seed_set(run_dir: Path, record: dict) -> None:
    """The seed set's folder, what this command trained and skipped, and mean ± std (min-max) per metric."""
    typer.echo(f"seed set: {run_dir} ({run_dir / 'seeds.json'})")
    if record.get("skipped"):
        typer.echo(f"already trained, skipped: seed(s) {', '.join(map(str, record['skipped']))}")
    complete = record.get("complete") or []
    missing = [s for s in record.get("seeds", []) if s not in complete]
    typer.echo(f"finished seeds: {', '.join(map(str, complete)) or 'none'}"
               + (f"; not finished: {', '.join(map(str, missing))}" if missing else ""))
    for key, agg in (record.get("aggregate") or {}).items():
        nonfinite = f", {agg['n_nonfinite']} non-finite left out" if agg.get("n_nonfinite") else ""
        if agg.get("n"):
            typer.echo(f"{key}: {agg['mean']:.4g} ± {agg['std']:.4g} (min-max {agg['min']:.4g}-{agg['max']:.4g}, "
                       f"n={agg['n']}{nonfinite})")
        else:
            typer.echo(f"{key}: no finite value ({agg.get('n_nonfinite', 0)} non-finite)")


def register(app: typer.Typer) -> None:
    app.command("train")(train_command)
