"""`admbench eval`: score predicted trajectories (JSON + rich table), or render the paper's tables."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from admbench.atomic import write_text_atomic
from admbench.errors import ConfigError, InputError


def _print_results(result) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title="admbench eval")
    for col in ("sequence", "poses", "ATE raw (m)", f"ATE {result.params['align']} (m)", "RPE t (m)",
                "RPE r (deg)", "t_rel (%)", "r_rel (deg/100 m)", "segments"):
        table.add_column(col, justify="right")
    fmt = lambda v: "--" if v is None or v != v else f"{v:.4f}"  # noqa: E731
    for name, s in result.sequences.items():
        table.add_row(name, str(s.n_poses), fmt(s.ate_raw["rmse"]),
                      fmt(s.ate_aligned["rmse"] if s.ate_aligned else None), fmt(s.rpe["translation"]["rmse"]),
                      fmt(s.rpe["rotation"]["rmse"]), fmt(s.drift.t_rel_percent), fmt(s.drift.r_rel_deg_per_100m),
                      str(s.drift.count))
    if len(result.sequences) > 1:
        d = result.pooled_drift
        table.add_row("pooled", "", "", "", "", "", fmt(d.t_rel_percent), fmt(d.r_rel_deg_per_100m), str(d.count))
    console = Console()
    console.print(table)
    for name, s in result.sequences.items():
        if s.matched_by == "timestamps" and (s.unmatched_pred or s.unmatched_gt):
            console.print(f"{name}: paired {s.n_poses} poses by timestamp (within "
                          f"{result.params['association']['max_diff_s']:g} s); {s.unmatched_pred} prediction and "
                          f"{s.unmatched_gt} ground-truth poses have no partner")


def eval_command(
    predictions: Optional[Path] = typer.Argument(None, help="Folder with one prediction file per sequence (05.txt)."),
    gt: Optional[Path] = typer.Option(None, "--gt", help="Ground truth: a KITTI poses/ folder, one pose file "
                                      "(KITTI or TUM) or an admbench store."),
    sequences: Optional[list[str]] = typer.Option(None, "--sequences", "-s", help="Sequences to score, comma list "
                                                  "(default: every prediction file)."),
    seq: Optional[list[str]] = typer.Option(None, "--seq", hidden=True, help="Older spelling of --sequences."),
    align: str = typer.Option("se3", "--align", help="Aligned ATE: se3 (the paper's *), sim3, or none."),
    rpe_delta: float = typer.Option(1, "--rpe-delta", help="RPE pair distance."),
    rpe_unit: str = typer.Option("frames", "--rpe-unit", help="Unit of --rpe-delta: frames or m."),
    t_max_diff: float = typer.Option(0.01, "--t-max-diff", help="Where prediction and ground truth both have "
                                     "timestamps (TUM files, stores), pair poses by nearest stamp within this "
                                     "many seconds (as evo_ape tum); otherwise frame by frame."),
    t_offset: float = typer.Option(0.0, "--t-offset", help="Seconds added to the prediction's timestamps for "
                                   "that pairing (evo's --t_offset)."),
    json_path: Optional[Path] = typer.Option(None, "--json", help="Write results as JSON (atomically)."),
    table: Optional[Path] = typer.Option(None, "--table", help="Results spec (YAML): render the paper's tables."),
    out: Optional[Path] = typer.Option(None, "--out", help="With --table: folder for the .md/.tex/.csv files."),
    fmt: str = typer.Option("all", "--format", help="With --table: md, latex, csv or all."),
    no_reported: bool = typer.Option(False, "--no-reported", help="With --table: leave out the paper's rows."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Folder for plots (trajectories, coloured by error, "
                                        "drift)."),
    plot_format: str = typer.Option("png", "--plot-format", help="Plot file format: png, pdf or svg."),
    save_results: Optional[Path] = typer.Option(None, "--save-results", help="Folder for evo result zips, one per "
                                                "sequence and metric (compare with evo_res)."),
) -> None:
    """Score trajectories: ATE (raw and aligned), RPE, KITTI t_rel / r_rel; or render the paper's tables."""
    if table is not None:
        _tables(table, out, fmt, not no_reported, plot, plot_format)
        return
    if predictions is None or gt is None:
        raise ConfigError("give a prediction folder and --gt (or --table SPEC)")
    from admbench.eval import evaluate, load_ground_truth, load_predictions
    from admbench.eval.trajectory_io import prediction_file

    from admbench.cli.vocabulary import legacy_notice, parse_sequences

    if seq:
        legacy_notice("--seq", "--sequences 05,07")
    wanted = parse_sequences(sequences, seq)
    gt_all = load_ground_truth(gt)
    if wanted:
        names = wanted
    else:
        if not predictions.is_dir():
            raise InputError("prediction folder not found", path=predictions)
        names = sorted(p.relative_to(predictions).with_suffix("").as_posix() for p in predictions.rglob("*.txt"))
        if not names:
            raise InputError("no prediction files (*.txt) in folder", path=predictions)
    for name in names:
        if name not in gt_all:
            raise InputError(f"no ground truth for sequence {name!r} in {gt}", path=prediction_file(predictions, name))
    pred = load_predictions(predictions, names)
    if rpe_unit == "frames":
        if not float(rpe_delta).is_integer() or rpe_delta < 1:
            raise ConfigError(f"--rpe-delta in frames must be a positive integer, got {rpe_delta}")
        rpe_delta = int(rpe_delta)
    try:
        result = evaluate(pred, {n: gt_all[n] for n in names}, rpe_delta=rpe_delta, rpe_unit=rpe_unit, align=align,
                          max_diff_s=t_max_diff, offset_s=t_offset)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    _print_results(result)
    if plot is not None:
        from admbench.eval.plots import plot_drift_by_length, plot_trajectories, plot_trajectory_errors

        methods = {predictions.name or "prediction": pred}
        plot_trajectories(gt_all, methods, plot, fmt=plot_format)
        plot_trajectory_errors(gt_all, methods, plot, fmt=plot_format, max_diff_s=t_max_diff, offset_s=t_offset)
        plot_drift_by_length(gt_all, methods, plot, max_diff_s=t_max_diff, offset_s=t_offset, fmt=plot_format)
    if save_results is not None:
        from admbench.eval.evo_results import save_results as write_zips

        zips = write_zips(pred, gt_all, save_results, method=predictions.name or "prediction", align=align,
                          rpe_delta=rpe_delta, rpe_unit=rpe_unit, max_diff_s=t_max_diff, offset_s=t_offset)
        typer.echo(f"wrote {len(zips)} evo result zips to {save_results}")
    if json_path is not None:
        write_text_atomic(json_path, json.dumps(result.to_dict(), indent=2, allow_nan=False) + "\n")
        typer.echo(f"wrote {json_path}")


def _tables(spec_path: Path, out: Optional[Path], fmt: str, reported: bool, plot: Optional[Path],
            plot_format: str = "png") -> None:
    from admbench.eval import tables as tb

    built, rendered = tb.render_tables(spec_path, out, fmt, include_reported=reported, plot_dir=plot,
                                       plot_format=plot_format)
    for t in built:
        typer.echo(tb.to_markdown(t))
    if out is not None:
        typer.echo(f"wrote {len(rendered)} files to {out}")


def register(app: typer.Typer) -> None:
    app.command("eval")(eval_command)
