"""`admbench eval`: score predicted trajectories (JSON + rich table), or render the paper's tables."""

from __future__ import annotations

from pathlib import Path

import typer

from admbench import json_io
from admbench.atomic import write_text_atomic
from admbench.cli.vocabulary import comma_list, seq_alias, sequence_alias
from admbench.errors import ConfigError
from admbench.output_paths import refuse_input


def _fmt(v) -> str:
    return "--" if v is None or v != v else f"{v:.4f}"


def _print_results(result) -> None:
    from rich.console import Console

    from admbench.cli.result_table import print_table
    from admbench.eval.metrics import METRICS, SEGMENTS

    align = result.params["align"]
    headers = ["sequence", "poses", *(m.terminal_header(align) for m in METRICS.values()), "segments"]
    rows = [[name, str(s.n_poses), *(_fmt(m.value(s)) for m in METRICS.values()), str(s.drift.count)]
            for name, s in result.sequences.items()]
    if len(result.sequences) > 1:
        d = result.pooled_drift
        rows.append(["pooled", "", *(_fmt(m.of_segments(d)) if m.over_sequences == SEGMENTS else ""
                                     for m in METRICS.values()), str(d.count)])
    console = Console()
    print_table(console, "admbench eval", headers, rows)
    for name, s in result.sequences.items():
        if s.matched_by == "timestamps" and (s.unmatched_pred or s.unmatched_gt):
            console.print(f"{name}: paired {s.n_poses} poses by timestamp (within "
                          f"{result.params['association']['max_diff_s']:g} s); {s.unmatched_pred} prediction and "
                          f"{s.unmatched_gt} ground-truth poses have no partner")


def _print_multi(results: dict, agg: dict, align: str) -> None:
    from rich.console import Console

    from admbench.cli.result_table import print_table
    from admbench.eval.metrics import METRICS
    from admbench.eval.multi_run import format_aggregate, pooled_values

    metrics = [(m.terminal_header(align), m.key) for m in METRICS.values()]
    heads = [head for head, _ in metrics]
    rows = [[name, *(format_aggregate(per_metric[key]) for _, key in metrics)]
            for name, per_metric in agg["sequences"].items()]
    rows.append(["pooled", *(format_aggregate(agg["pooled"].get(key, {})) for _, key in metrics)])
    console = Console()
    print_table(console, f"admbench eval: {len(results)} runs, mean ± std (n)", ["sequence", *heads], rows)
    per_run = [[label, *(_fmt(pooled_values(res).get(key)) for _, key in metrics)] for label, res in results.items()]
    print_table(console, "per run (pooled)", ["run", *heads], per_run)


def _print_compared(results: dict, align: str) -> None:
    """Several methods: one row per method and sequence (and pooled), as evo_res compares results; no mean."""
    from rich.console import Console

    from admbench.cli.result_table import print_table
    from admbench.eval.metrics import METRICS
    from admbench.eval.multi_run import pooled_values

    metrics = list(METRICS.values())
    rows = []
    for label, result in results.items():
        rows += [[label, name, *(_fmt(m.value(s)) for m in metrics)] for name, s in result.sequences.items()]
        if len(result.sequences) > 1:
            pooled = pooled_values(result)
            rows.append([label, "pooled", *(_fmt(pooled.get(m.key)) for m in metrics)])
    print_table(Console(), f"admbench eval: {len(results)} methods compared (pass --runs for runs of one method)",
                ["method", "sequence", *(m.terminal_header(align) for m in metrics)], rows)


def check_output_file(path: Path, option: str) -> None:
    """Refuse, before any work, an output file that cannot be written: a folder, a read-only file, or a
    location whose nearest existing folder is not writable."""
    import os
    import stat

    if path.is_dir():
        raise ConfigError(f"{option} {path}: is a folder, not a file")
    if path.exists():
        mode = path.stat().st_mode
        if not mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH) or not os.access(path, os.W_OK):
            raise ConfigError(f"{option} {path}: the file is read-only; refusing to replace it (choose another "
                              "path or make it writable)")
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise ConfigError(f"{option} {path}: cannot write into {folder} (not a writable folder)")


def write_output_file(path: Path, text: str, option: str) -> None:
    """Write ``text`` atomically; a permission problem is one line, not a traceback."""
    from admbench.disk_full import is_disk_full

    check_output_file(path, option)
    try:
        write_text_atomic(path, text)
    except OSError as exc:
        if is_disk_full(exc):
            raise
        raise ConfigError(f"{option} {path}: cannot be written ({exc.strerror or exc})") from None


def eval_command(
    predictions: list[Path] | None = typer.Argument(None, help="Prediction folder(s): one file per sequence "
                                                       "(05.txt), an `admbench predict` output folder (or its "
                                                       "trajectories/), or a prediction seed set; several "
                                                       "folders are methods compared side by side (with --runs: "
                                                       "runs of one method), a seed set is reported per run and "
                                                       "as mean ± std (n)."),
    runs: bool = typer.Option(False, "--runs", help="The prediction folders are runs (seeds) of one method: report "
                              "each and their mean ± std (n)."),
    gt: Path | None = typer.Option(None, "--gt", help="Ground truth: a KITTI poses/ folder, one pose file "
                                      "(KITTI or TUM) or an admbench store (default for `admbench predict` "
                                      "folders: their ground_truth/)."),
    sequences: list[str] | None = typer.Option(None, "--sequences", "-s", help="Sequences to score, comma list "
                                                  "(default: every prediction file)."),
    seq: list[str] | None = seq_alias(),
    sequence: list[str] | None = sequence_alias(),
    align: str = typer.Option("se3", "--align", help="Aligned ATE: se3 (the paper's *), sim3, or none."),
    rpe_delta: float = typer.Option(1, "--rpe-delta", help="RPE pair distance."),
    rpe_unit: str = typer.Option("frames", "--rpe-unit", help="Unit of --rpe-delta: frames or m."),
    t_max_diff: float = typer.Option(0.01, "--t-max-diff", help="Where prediction and ground truth both have "
                                     "timestamps (TUM files, stores), pair poses by nearest stamp within this "
                                     "many seconds (as evo_ape tum); otherwise frame by frame."),
    t_offset: float = typer.Option(0.0, "--t-offset", help="Seconds added to the prediction's timestamps for "
                                   "that pairing (evo's --t_offset)."),
    gt_times: Path | None = typer.Option(None, "--gt-times", help="Frame times of KITTI-format ground truth "
                                            "(KITTI times.txt, or a folder with <seq>.txt / <seq>/times.txt), so "
                                            "a TUM estimate with dropped poses pairs by time."),
    est_times: Path | None = typer.Option(None, "--est-times", help="Frame times of KITTI-format estimates, "
                                             "as --gt-times."),
    json_path: Path | None = typer.Option(None, "--json", help="Write results as JSON (atomically)."),
    trust_unhashed: bool = typer.Option(False, "--trust-unhashed", help="Score admbench prediction folders whose "
                                        "completion record has no file hashes (an older admbench; not verified)."),
    table: Path | None = typer.Option(None, "--table", help="Results spec (YAML): render the paper's tables."),
    out: Path | None = typer.Option(None, "--out", "-o", help="With --table: folder for the .md/.tex/.csv files."),
    fmt: str = typer.Option("all", "--format", help="With --table: md, latex, csv or all."),
    no_reported: bool = typer.Option(False, "--no-reported", help="With --table: leave out the paper's rows."),
    plot: Path | None = typer.Option(None, "--plot", help="Folder for plots (trajectories, coloured by error, "
                                        "drift)."),
    plot_format: str = typer.Option("png", "--plot-format", help="Plot file format: png, pdf or svg."),
    plot_mode: str | None = typer.Option(None, "--plot-mode", help="Plane of the trajectory plots: xy, xz or "
                                            "yz (default: the dataset's ground plane, KITTI x-z, CARLA-Loc and "
                                            "bags x-y)."),
    name: list[str] | None = typer.Option(None, "--name", help="Name of the run in evo result files "
                                             "(est_name) and plot legends, one per prediction folder, comma "
                                             "list (default: the training run's name, else the folder's)."),
    save_results: Path | None = typer.Option(None, "--save-results", help="Folder for evo result zips, one per "
                                                "sequence and metric (compare with evo_res); written complete or "
                                                "not at all."),
) -> None:
    """Score trajectories: ATE (raw and aligned), RPE, KITTI t_rel / r_rel; or render the paper's tables."""
    from admbench.eval.plot_plane import check_plane

    check_plane(plot_mode)
    if table is not None:
        _tables(table, out, fmt, not no_reported, plot, plot_format, plot_mode)
        return
    if out is not None:
        raise ConfigError("--out is the folder of --table's files; scores are written with --json FILE "
                          "(and plots with --plot DIR)")
    if not predictions:
        raise ConfigError("give a prediction folder (or several, or a seed set) and --gt (or --table SPEC)")
    from admbench.cli.vocabulary import wanted_sequences
    from admbench.eval.scoring import EvalRequest, evaluate_folders

    wanted = wanted_sequences(sequences, seq, sequence)
    if json_path is not None:
        check_output_file(json_path, "--json")
        refuse_input(json_path, [*predictions, gt, gt_times, est_times], "--json", new_inside=True)
    report = evaluate_folders(EvalRequest(
        predictions=tuple(predictions), gt=gt, sequences=tuple(wanted or ()), align=align, rpe_delta=rpe_delta,
        rpe_unit=rpe_unit, max_diff_s=t_max_diff, offset_s=t_offset, gt_times=gt_times, est_times=est_times,
        names=_names(name), save_results=save_results, trust_unhashed=trust_unhashed, runs=runs))
    _report(report, plot, plot_format, plot_mode, save_results, json_path)


def _report(report, plot: Path | None, plot_format: str, plot_mode: str | None,
            save_results: Path | None, json_path: Path | None) -> None:
    """Print the results, then write the plots, the evo result zips and the JSON that were asked for."""
    from admbench.eval.scoring import plot_report, save_evo_results

    document = report.document()
    if report.multi:
        _print_multi(report.results, document["aggregate"], report.request.align)
    elif report.compared:
        _print_compared(report.results, report.request.align)
    else:
        _print_results(next(iter(report.results.values())))
    if plot is not None:
        for f in plot_report(report, plot, plot_format, plot_mode):
            typer.echo(f.describe())
    if save_results is not None:
        count = save_evo_results(report, save_results)
        typer.echo(f"wrote {plural(count, 'evo result zip')} to {save_results}")
    if json_path is not None:
        write_output_file(json_path, json_io.dumps(document, indent=2) + "\n", "--json")
        typer.echo(f"wrote {json_path}")


def _names(name) -> tuple[str, ...]:
    """`--name` values; one that is given but empty is an error (it would silently mean: the default names)."""
    given = [name] if isinstance(name, str) else list(name or [])
    names = tuple(comma_list(name)) if given else ()
    if given and (not names or any(not part.strip() for g in given for part in str(g).split(","))):
        raise ConfigError("--name: give one non-empty name per run (comma list); the value given is empty")
    return names


def plural(n: int, noun: str) -> str:
    """`1 file`, `2 files`."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _tables(spec_path: Path, out: Path | None, fmt: str, reported: bool, plot: Path | None,
            plot_format: str = "png", plot_mode: str | None = None) -> None:
    from admbench.eval import tables as tb
    from admbench.output_paths import refuse_overlap

    spec = tb.load_spec(spec_path)
    inputs = [spec_path]
    for row in spec["rows"]:   # the predictions and ground truth the spec reads
        preds = row["predictions"]
        inputs += [*(preds if isinstance(preds, list) else [preds]), row["gt"]]
    for folder in (out, plot):   # never written through a link, never onto the spec or into what it reads
        if folder is not None:
            refuse_overlap(folder, inputs)
    plots: list = []
    built, rendered = tb.render_tables(spec_path, out, fmt, include_reported=reported, plot_dir=plot,
                                       plot_format=plot_format, plot_mode=plot_mode, plots=plots)
    for t in built:
        typer.echo(tb.to_markdown(t))
    if out is not None:
        typer.echo(f"wrote {plural(len(rendered), 'file')} to {out}")
    for f in plots:
        typer.echo(f.describe())


def register(app: typer.Typer) -> None:
    app.command("eval")(eval_command)
