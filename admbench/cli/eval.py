"""`admbench eval`: score predicted trajectories (JSON + rich table), or render the paper's tables."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from admbench import json_io
from admbench.cli.vocabulary import comma_list, sequence_alias, seq_alias
from admbench.atomic import write_text_atomic
from admbench.errors import ConfigError, InputError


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


#: Marker kind of a `--save-results` folder (what a later eval may replace).
EVO_RESULTS_KIND = "evo-results"


def _save_result_zips(sources, loaded: dict, gt_all: dict, target: Path, inputs: list, names: dict,
                      **options) -> int:
    """evo result zips of every run, written into a hidden sibling of ``target`` renamed to it at the end
    (an earlier `--save-results` folder there is replaced; anything else is refused before any work)."""
    import shutil
    import tempfile

    from admbench.eval.evo_results import save_results as write_zips
    from admbench.ownership import write_marker
    from admbench.predict.folder import replace_folder

    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.partial-"))
    try:
        write_marker(tmp, EVO_RESULTS_KIND, runs=[s.label for s in sources])
        count = 0
        for s in sources:
            folder = tmp if len(sources) == 1 else tmp / s.label
            count += len(write_zips(loaded[s.label], gt_all, folder, method=names[s.label], **options))
        replace_folder(tmp, target, EVO_RESULTS_KIND, inputs)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return count


def eval_command(
    predictions: Optional[list[Path]] = typer.Argument(None, help="Prediction folder(s): one file per sequence "
                                                       "(05.txt), an `admbench predict` output folder (or its "
                                                       "trajectories/), or a prediction seed set; several "
                                                       "folders or a seed set are reported per run and as "
                                                       "mean ± std (n)."),
    gt: Optional[Path] = typer.Option(None, "--gt", help="Ground truth: a KITTI poses/ folder, one pose file "
                                      "(KITTI or TUM) or an admbench store (default for `admbench predict` "
                                      "folders: their ground_truth/)."),
    sequences: Optional[list[str]] = typer.Option(None, "--sequences", "-s", help="Sequences to score, comma list "
                                                  "(default: every prediction file)."),
    seq: Optional[list[str]] = seq_alias(),
    sequence: Optional[list[str]] = sequence_alias(),
    align: str = typer.Option("se3", "--align", help="Aligned ATE: se3 (the paper's *), sim3, or none."),
    rpe_delta: float = typer.Option(1, "--rpe-delta", help="RPE pair distance."),
    rpe_unit: str = typer.Option("frames", "--rpe-unit", help="Unit of --rpe-delta: frames or m."),
    t_max_diff: float = typer.Option(0.01, "--t-max-diff", help="Where prediction and ground truth both have "
                                     "timestamps (TUM files, stores), pair poses by nearest stamp within this "
                                     "many seconds (as evo_ape tum); otherwise frame by frame."),
    t_offset: float = typer.Option(0.0, "--t-offset", help="Seconds added to the prediction's timestamps for "
                                   "that pairing (evo's --t_offset)."),
    gt_times: Optional[Path] = typer.Option(None, "--gt-times", help="Frame times of KITTI-format ground truth "
                                            "(KITTI times.txt, or a folder with <seq>.txt / <seq>/times.txt), so "
                                            "a TUM estimate with dropped poses pairs by time."),
    est_times: Optional[Path] = typer.Option(None, "--est-times", help="Frame times of KITTI-format estimates, "
                                             "as --gt-times."),
    json_path: Optional[Path] = typer.Option(None, "--json", help="Write results as JSON (atomically)."),
    table: Optional[Path] = typer.Option(None, "--table", help="Results spec (YAML): render the paper's tables."),
    out: Optional[Path] = typer.Option(None, "--out", help="With --table: folder for the .md/.tex/.csv files."),
    fmt: str = typer.Option("all", "--format", help="With --table: md, latex, csv or all."),
    no_reported: bool = typer.Option(False, "--no-reported", help="With --table: leave out the paper's rows."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Folder for plots (trajectories, coloured by error, "
                                        "drift)."),
    plot_format: str = typer.Option("png", "--plot-format", help="Plot file format: png, pdf or svg."),
    plot_mode: Optional[str] = typer.Option(None, "--plot-mode", help="Plane of the trajectory plots: xy, xz or "
                                            "yz (default: the dataset's ground plane, KITTI x-z, CARLA-Loc and "
                                            "bags x-y)."),
    name: Optional[list[str]] = typer.Option(None, "--name", help="Name of the run in evo result files "
                                             "(est_name) and plot legends, one per prediction folder, comma "
                                             "list (default: the training run's name, else the folder's)."),
    save_results: Optional[Path] = typer.Option(None, "--save-results", help="Folder for evo result zips, one per "
                                                "sequence and metric (compare with evo_res); written complete or "
                                                "not at all."),
) -> None:
    """Score trajectories: ATE (raw and aligned), RPE, KITTI t_rel / r_rel; or render the paper's tables."""
    from admbench.eval.plot_plane import check_plane

    check_plane(plot_mode)
    if table is not None:
        _tables(table, out, fmt, not no_reported, plot, plot_format, plot_mode)
        return
    if not predictions:
        raise ConfigError("give a prediction folder (or several, or a seed set) and --gt (or --table SPEC)")
    from admbench.eval import evaluate, load_ground_truth, load_predictions
    from admbench.eval.trajectory_io import prediction_file
    from admbench.predict import folder as pf

    from admbench.cli.vocabulary import wanted_sequences

    wanted = wanted_sequences(sequences, seq, sequence)
    if json_path is not None:
        check_output_file(json_path, "--json")
    sources = pf.resolve_sources(predictions)
    from admbench.eval.run_names import run_names

    names_given = run_names(sources, comma_list(name))
    if gt is None:
        gt = sources[0].ground_truth
        if gt is None or any(s.ground_truth is None for s in sources):
            raise ConfigError("give --gt (ground truth): only `admbench predict` folders carry their own")
    inputs = [s.given for s in sources] + [gt]
    if save_results is not None:
        from admbench.ownership import check_replaceable

        check_replaceable(save_results, EVO_RESULTS_KIND, inputs)
    from admbench.eval.frame_times import with_times

    gt_all = load_ground_truth(gt)
    names_of = {}
    for s in sources:
        held = pf.sequence_names(s)
        if wanted:
            if s.record is not None:
                absent = [n for n in wanted if n not in held]
                if absent:
                    raise InputError(f"sequence(s) {', '.join(absent)} not predicted in this folder (it holds "
                                     f"{', '.join(held) or 'none'})", path=s.trajectories)
            names_of[s.label] = list(wanted)
        else:
            if not held:
                raise InputError("no prediction files (*.txt) in folder", path=s.trajectories)
            names_of[s.label] = held
    names = names_of[sources[0].label]
    for s in sources[1:]:
        if set(names_of[s.label]) != set(names):
            only_first = sorted(set(names) - set(names_of[s.label]))
            only_here = sorted(set(names_of[s.label]) - set(names))
            raise InputError("runs hold different sequences than " + f"{sources[0].given}: " + "; ".join(
                ([f"lacks {', '.join(only_first)}"] if only_first else []) +
                ([f"also has {', '.join(only_here)}"] if only_here else [])), path=s.given)
    for name in names:
        if name not in gt_all:
            held = ", ".join(sorted(gt_all)) or "none"
            raise InputError(f"no ground truth for sequence {name!r} in {gt} (it holds {held}; a ground-truth "
                             f"file is matched by its stem: {name}.txt, or pass the sequence's store)",
                             path=prediction_file(sources[0].trajectories, name))
    gt_all = {**gt_all, **with_times({n: gt_all[n] for n in names}, gt_times, "--gt-times")}   # scored ones
    loaded = {}
    for s in sources:
        loaded[s.label] = with_times(load_predictions(s.trajectories, names), est_times, "--est-times")
        pf.check_pose_counts(s, loaded[s.label])
    if rpe_unit == "frames":
        if not float(rpe_delta).is_integer() or rpe_delta < 1:
            raise ConfigError(f"--rpe-delta in frames must be a positive integer, got {rpe_delta}")
        rpe_delta = int(rpe_delta)
    results = {}
    try:
        for s in sources:
            results[s.label] = evaluate(loaded[s.label], {n: gt_all[n] for n in names}, rpe_delta=rpe_delta,
                                        rpe_unit=rpe_unit, align=align, max_diff_s=t_max_diff, offset_s=t_offset)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    multi = len(sources) > 1 or any(s.seed is not None for s in sources)   # a seed set of one seed too
    if multi:
        from admbench.eval.multi_run import multi_run_dict

        document = multi_run_dict(results, {s.label: str(s.given) for s in sources})
        _print_multi(results, document["aggregate"], align)
    else:
        document = next(iter(results.values())).to_dict()
        _print_results(next(iter(results.values())))
    if plot is not None:
        _plots(gt, gt_all, sources, {names_given[s.label]: loaded[s.label] for s in sources}, names, plot,
               plot_format, plot_mode, max_diff_s=t_max_diff, offset_s=t_offset)
    if save_results is not None:
        count = _save_result_zips(sources, loaded, gt_all, save_results, inputs, names_given, align=align,
                                  rpe_delta=rpe_delta, rpe_unit=rpe_unit, max_diff_s=t_max_diff, offset_s=t_offset)
        typer.echo(f"wrote {plural(count, 'evo result zip')} to {save_results}")
    if json_path is not None:
        write_output_file(json_path, json_io.dumps(document, indent=2) + "\n", "--json")
        typer.echo(f"wrote {json_path}")


def plural(n: int, noun: str) -> str:
    """`1 file`, `2 files`."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _plots(gt: Path, gt_all: dict, sources, methods: dict, names: list, plot: Path, plot_format: str,
           plot_mode: Optional[str], **pairing) -> None:
    """Every plot of one eval, each in its sequence's ground plane; one line per file written."""
    from admbench.eval.plot_plane import choose_planes, record_datasets, store_dataset
    from admbench.eval.plots import plot_drift_by_length, plot_trajectories, plot_trajectory_errors

    gt_dataset = store_dataset(gt)
    datasets = dict.fromkeys(names, gt_dataset) if gt_dataset else {}
    for s in sources:
        datasets.update(record_datasets(s.record))
    planes = choose_planes(gt_all, names, datasets, plot_mode)
    files = plot_trajectories(gt_all, methods, plot, fmt=plot_format, planes=planes)
    files += plot_trajectory_errors(gt_all, methods, plot, fmt=plot_format, planes=planes, **pairing)
    files.append(plot_drift_by_length(gt_all, methods, plot, fmt=plot_format, **pairing))
    for f in files:
        typer.echo(f.describe())


def _tables(spec_path: Path, out: Optional[Path], fmt: str, reported: bool, plot: Optional[Path],
            plot_format: str = "png", plot_mode: Optional[str] = None) -> None:
    from admbench.eval import tables as tb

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
