"""Score prediction folders against ground truth: what `admbench eval` decides, as one library call.

`evaluate_folders(EvalRequest(...)) -> EvalReport` resolves the prediction folders (trajectory folders,
`admbench predict` folders, prediction seed sets), chooses the sequences to score, resolves the ground truth
(`--gt`, else the prediction folders' own `ground_truth/`) and checks that it covers them, stamps frame times,
and scores every run (`admbench.eval.evaluate`). `EvalReport.document()` is eval's JSON; `plot_report` and
`save_evo_results` write its plots and evo result zips. As evo's `ape()` next to its `run(args)`, the command
(`admbench.cli.eval`) only parses options, calls these, and prints or writes what they return.

Errors name the command's options (`--gt`, `--rpe-delta`, ...), as the command reports them; an error is an
`AdmbenchError` (one line, exit status 2 from the command).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from admbench.errors import ConfigError, InputError

log = logging.getLogger(__name__)

#: Marker kind of a `--save-results` folder (what a later eval may replace).
EVO_RESULTS_KIND = "evo-results"


@dataclass(frozen=True)
class EvalRequest:
    """What to score and how (the options of `admbench eval` without its outputs)."""

    predictions: tuple[Path, ...]           #: prediction folder(s), `admbench predict` folders or seed sets
    gt: Path | None = None               #: ground truth; None: the `admbench predict` folders' own
    sequences: tuple[str, ...] = ()         #: sequences to score; empty: every prediction file
    align: str = "se3"                      #: aligned ATE: se3, sim3 or none
    rpe_delta: float = 1                    #: RPE pair distance ...
    rpe_unit: str = "frames"                #: ... in frames or m
    max_diff_s: float = 0.01                #: timestamp pairing tolerance (evo's --t_max_diff)
    offset_s: float = 0.0                   #: added to the predictions' timestamps (evo's --t_offset)
    gt_times: Path | None = None         #: frame times of KITTI-format ground truth
    est_times: Path | None = None        #: frame times of KITTI-format estimates
    names: tuple[str, ...] = ()             #: run names (evo `est_name`, plot legends); empty: the defaults
    save_results: Path | None = None     #: a folder `save_evo_results` will fill: refused before any work
    trust_unhashed: bool = False            #: score prediction folders whose record has no file hashes
    runs: bool = False                      #: several folders are runs (seeds) of one method: mean ± std (n)
    #: unless it is empty, absent or an earlier `--save-results` folder


@dataclass
class EvalReport:
    """Everything one eval scored: the runs, their trajectories, the ground truth and the results."""

    request: EvalRequest
    sources: list                    #: `PredictionSource` of every run
    gt: Path                         #: the ground truth used
    inputs: list[Path]               #: every input path (what no output may replace)
    sequences: list[str]             #: the scored sequences
    ground_truth: dict               #: every ground-truth trajectory (the scored ones with their frame times)
    predictions: dict[str, dict]     #: run label -> sequence -> trajectory
    results: dict                    #: run label -> `EvalResult`
    run_names: dict[str, str]        #: run label -> its name outside admbench
    rpe_delta: float | int           #: the RPE pair distance as scored (an int in frames)

    @property
    def multi(self) -> bool:
        """Reported per run and as mean ± std (n): a seed set (of one seed too), or several folders said to be runs
        of one method (`EvalRequest.runs`)."""
        return (len(self.sources) > 1 and self.request.runs) or any(s.seed is not None for s in self.sources)

    @property
    def compared(self) -> bool:
        """Several folders that are not runs of one method: methods compared side by side, never averaged."""
        return len(self.sources) > 1 and not self.multi

    def document(self) -> dict[str, Any]:
        """Eval's JSON: one run's `EvalResult.to_dict()`; runs and their aggregate; or methods side by side."""
        if self.multi:
            from admbench.eval.multi_run import multi_run_dict

            return multi_run_dict(self.results, {s.label: str(s.given) for s in self.sources})
        if self.compared:
            return {"methods": list(self.results), "folders": {s.label: str(s.given) for s in self.sources},
                    "per_method": {label: r.to_dict() for label, r in self.results.items()}}
        return next(iter(self.results.values())).to_dict()


def evaluate_folders(request: EvalRequest) -> EvalReport:
    """Resolve, check and score ``request`` (see the module docstring); nothing is written."""
    from admbench.eval import load_ground_truth, load_predictions
    from admbench.eval.frame_times import with_times
    from admbench.eval.run_names import run_names
    from admbench.predict import folder as pf

    if len(request.predictions) == 1 and Path(request.predictions[0]).is_file():
        return _evaluate_file_pair(request)
    sources = pf.resolve_sources(request.predictions, trust_unhashed=request.trust_unhashed)
    names_given = run_names(sources, list(request.names))
    gt = _ground_truth_path(sources, request.gt)
    inputs = [s.given for s in sources] + [gt]
    if request.save_results is not None:
        from admbench.ownership import check_replaceable

        check_replaceable(request.save_results, EVO_RESULTS_KIND, inputs)
    gt_all = load_ground_truth(gt)
    names = _scored_sequences(sources, list(request.sequences))
    _check_ground_truth(names, gt_all, gt, sources)
    gt_all = {**gt_all, **with_times({n: gt_all[n] for n in names}, request.gt_times, "--gt-times")}  # scored ones
    loaded = {}
    for s in sources:
        own = s.record is not None   # an admbench prediction: a diverged model is scored, and flagged
        loaded[s.label] = with_times(load_predictions(s.trajectories, names, bounded=not own), request.est_times,
                                     "--est-times")
        if own:
            _flag_diverged(s, loaded[s.label])
        pf.check_pose_counts(s, loaded[s.label])
    rpe_delta = _rpe_delta(request.rpe_delta, request.rpe_unit, {n: gt_all[n] for n in names})
    results = _score(request, loaded, {n: gt_all[n] for n in names}, rpe_delta)
    return EvalReport(request, sources, gt, inputs, names, gt_all, loaded, results, names_given, rpe_delta)


def _evaluate_file_pair(request: EvalRequest) -> EvalReport:
    """evo's habit: one estimate file against one ground-truth file (``eval est.txt --gt gt.txt``), paired whatever
    their names; the sequence is named after the ground-truth file."""
    from admbench.eval.frame_times import with_times
    from admbench.eval.trajectory_io import read_trajectory
    from admbench.predict.folder import PredictionSource

    est, gt = Path(request.predictions[0]), request.gt
    if gt is None or not Path(gt).is_file():
        raise ConfigError(f"{est} is one trajectory file: give its ground truth as one file too (--gt FILE), or put "
                          "the estimates in a folder named like the ground truth's files")
    gt = Path(gt)
    name = gt.stem
    if request.sequences and list(request.sequences) != [name]:
        raise ConfigError(f"-s: a file pair holds one sequence, {name!r} (the ground-truth file's name)")
    source = PredictionSource(label=est.stem, trajectories=est.parent, given=est, record=None)
    gt_all = with_times({name: read_trajectory(gt)}, request.gt_times, "--gt-times")
    loaded = {source.label: with_times({name: read_trajectory(est)}, request.est_times, "--est-times")}
    rpe_delta = _rpe_delta(request.rpe_delta, request.rpe_unit, gt_all)
    results = _score(request, loaded, gt_all, rpe_delta)
    from admbench.eval.run_names import run_names

    names_given = run_names([source], list(request.names))
    return EvalReport(request, [source], gt, [est, gt], [name], gt_all, loaded, results, names_given, rpe_delta)


def _flag_diverged(source, trajectories: dict) -> None:
    """Warn (once per sequence) where a model's own prediction left the bound external files are held to."""
    from admbench.eval.trajectory_io import MAX_POSITION_M

    for name, traj in trajectories.items():
        far = np.abs(traj.poses[:, :3, 3]).max(axis=1) > MAX_POSITION_M
        if far.any():
            log.warning("%s: sequence %s diverged: from pose %d on it lies beyond %g m of the origin; scored as "
                        "predicted", source.given, name, int(np.argmax(far)), MAX_POSITION_M)


def _ground_truth_path(sources: Sequence, gt: Path | None) -> Path:
    """``gt`` as given, else the `admbench predict` folders' own (refused unless every run has one)."""
    if gt is None:
        gt = sources[0].ground_truth
        if gt is None or any(s.ground_truth is None for s in sources):
            raise ConfigError("give --gt (ground truth): only `admbench predict` folders carry their own")
    return gt


def _scored_sequences(sources: Sequence, wanted: list[str]) -> list[str]:
    """The sequences to score: ``wanted`` (which a prediction folder's record must list), else every one held;
    every run must hold the same."""
    from admbench.predict import folder as pf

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
        _check_same_sequences(sources[0], names, s, names_of[s.label])
    return names


def _check_same_sequences(first, names: list[str], source, theirs: list[str]) -> None:
    if set(theirs) != set(names):
        only_first = sorted(set(names) - set(theirs))
        only_here = sorted(set(theirs) - set(names))
        raise InputError("runs hold different sequences than " + f"{first.given}: " + "; ".join(
            ([f"lacks {', '.join(only_first)}"] if only_first else []) +
            ([f"also has {', '.join(only_here)}"] if only_here else [])), path=source.given)


def _check_ground_truth(names: list[str], gt_all: dict, gt: Path, sources: Sequence) -> None:
    """Every scored sequence has ground truth (matched by the file's stem)."""
    from admbench.eval.trajectory_io import prediction_file

    for name in names:
        if name not in gt_all:
            held = ", ".join(sorted(gt_all)) or "none"
            raise InputError(f"no ground truth for sequence {name!r} in {gt} (it holds {held}; a ground-truth "
                             f"file is matched by its stem: {name}.txt, or pass the sequence's store)",
                             path=prediction_file(sources[0].trajectories, name))


def _rpe_delta(rpe_delta: float, rpe_unit: str, gt: dict) -> float | int:
    """The RPE pair distance: a positive integer in frames, a positive length in metres, and in either unit
    short enough that every scored sequence has at least one pair (checked before scoring, against the
    ground truth: the shortest sequence's pose count or path length)."""
    if rpe_unit == "frames":
        if not math.isfinite(rpe_delta) or not float(rpe_delta).is_integer() or rpe_delta < 1:
            raise ConfigError(f"--rpe-delta in frames must be a positive integer, got {rpe_delta}")
        rpe_delta = int(rpe_delta)
        name, poses = min(((n, len(t)) for n, t in gt.items()), key=lambda x: x[1], default=(None, 0))
        if name is not None and rpe_delta > poses - 1:
            raise ConfigError(f"--rpe-delta {rpe_delta} frames: sequence {name} has {poses} poses, so no pair is "
                              f"{rpe_delta} frames apart; give at most {max(poses - 1, 1)}")
    elif rpe_unit == "m":
        if not math.isfinite(rpe_delta) or rpe_delta <= 0:
            raise ConfigError(f"--rpe-delta in metres must be a positive finite length, got {rpe_delta}")
        lengths = {n: float(np.linalg.norm(np.diff(t.poses[:, :3, 3], axis=0), axis=1).sum()) for n, t in gt.items()}
        name = min(lengths, key=lengths.get, default=None)
        if name is not None and rpe_delta > lengths[name]:
            raise ConfigError(f"--rpe-delta {rpe_delta:g} m: sequence {name}'s ground truth is {lengths[name]:.1f} m "
                              f"long, so no pair is {rpe_delta:g} m apart; give at most {lengths[name]:.1f}")
    return rpe_delta


def _score(request: EvalRequest, loaded: dict, gt: dict, rpe_delta: float | int) -> dict:
    """Run label -> `EvalResult`; a metric's refusal (ValueError) is a `ConfigError`."""
    from admbench.eval import evaluate

    results = {}
    try:
        for label, pred in loaded.items():
            results[label] = evaluate(pred, gt, rpe_delta=rpe_delta, rpe_unit=request.rpe_unit,
                                      align=request.align, max_diff_s=request.max_diff_s,
                                      offset_s=request.offset_s)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    except Exception as exc:   # evo's FilterException: a pair distance its filter cannot meet
        if type(exc).__name__ != "FilterException":
            raise
        raise ConfigError(f"--rpe-delta {request.rpe_delta:g} {request.rpe_unit}: {exc}") from None
    return results


def plot_report(report: EvalReport, folder: Path, fmt: str = "png", mode: str | None = None) -> list:
    """Every plot of one eval (trajectories, coloured by error, drift), each in its sequence's ground plane
    (``mode``: xy, xz or yz for all); returns the `PlotFile`s written."""
    from admbench.eval.plot_plane import choose_planes, record_datasets, store_dataset
    from admbench.eval.plots import plot_drift_by_length, plot_trajectories, plot_trajectory_errors

    gt_all, names = report.ground_truth, report.sequences
    methods = {report.run_names[s.label]: report.predictions[s.label] for s in report.sources}
    pairing = dict(max_diff_s=report.request.max_diff_s, offset_s=report.request.offset_s)
    gt_dataset = store_dataset(report.gt)
    datasets = dict.fromkeys(names, gt_dataset) if gt_dataset else {}
    for s in report.sources:
        datasets.update(record_datasets(s.record))
    planes = choose_planes(gt_all, names, datasets, mode)
    files = plot_trajectories(gt_all, methods, folder, fmt=fmt, planes=planes)
    files += plot_trajectory_errors(gt_all, methods, folder, fmt=fmt, planes=planes, **pairing)
    files.append(plot_drift_by_length(gt_all, methods, folder, fmt=fmt, **pairing))
    return files


def save_evo_results(report: EvalReport, target: Path) -> int:
    """evo result zips of every run (one per sequence and metric; a folder per run when there are several),
    written into a hidden sibling of ``target`` renamed to it at the end (an earlier `--save-results` folder
    there is replaced); returns how many were written."""
    import shutil
    import tempfile

    from admbench.eval.evo_results import save_results as write_zips
    from admbench.ownership import write_marker
    from admbench.predict.folder import replace_folder

    r = report.request
    options = dict(align=r.align, rpe_delta=report.rpe_delta, rpe_unit=r.rpe_unit, max_diff_s=r.max_diff_s,
                   offset_s=r.offset_s)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.partial-"))
    try:
        write_marker(tmp, EVO_RESULTS_KIND, runs=[s.label for s in report.sources])
        count = 0
        for s in report.sources:
            folder = tmp if len(report.sources) == 1 else tmp / s.label
            count += len(write_zips(report.predictions[s.label], report.ground_truth, folder,
                                    method=report.run_names[s.label], **options))
        replace_folder(tmp, target, EVO_RESULTS_KIND, report.inputs)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return count
