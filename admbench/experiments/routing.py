"""Does the router follow degradation? A controlled test of ADM-Fusion's central claim.

A small model is trained where a degradation (``SENSOR=KIND[:LEVEL]``, admbench.degrade.window) hits a
fraction of the training windows; a second, otherwise identical model is trained on clean windows
only. Both predict held-out sequences twice: clean, and with the degradation on every other span of
frames. Reported per branch: the degraded sensor's mean router weight on the degraded steps, clean vs
degraded (the same steps in both predictions), with their ratio; the drift (pooled t_rel, mean ATE) of
every prediction; and a plot in the style of the paper's Fig. 5 (weights along a sequence, degraded
spans shaded). The router "follows" the degradation when the weight at least halves and the
degradation-trained model's drift on degraded sequences stays closer to its clean drift than the
clean-trained model's does.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from admbench import json_io
from admbench.atomic import write_text_atomic
from admbench.config.fields import default_of
from admbench.config.train import TrainConfig
from admbench.errors import ConfigError
from admbench.output_paths import refuse_overlap


@dataclass(frozen=True)
class RoutingSetup:
    """What to train and how to degrade (defaults: tiny LVIO, IMU noise on half the windows)."""

    config: str = "tiny"
    sensors: str = "LVIO"
    degrade: str = "imu=noise:2"        #: the sensor the tiny model relies on (a degraded camera costs it nothing)
    degrade_prob: float = 0.5
    epochs: int = 4
    span: int = 20                      #: test-time: degrade every other span of this many frames
    seed: int = 0
    stride: int = 2
    overrides: tuple[str, ...] = ()     #: further config overrides for both models
    extra_train_overrides: tuple[str, ...] = field(default=())  #: overrides for the degradation-trained one only

    def config_overrides(self, degraded: bool) -> list[str]:
        base = [f"model.sensors={self.sensors}", f"train.seed={self.seed}", f"train.stride={self.stride}",
                *self.overrides]
        if degraded:
            base += [f"data.augment.degrade=[{self.degrade}]", f"data.augment.degrade_prob={self.degrade_prob}",
                     *self.extra_train_overrides]
        return base


def degraded_steps(frames: dict[str, list[list[int]]], sequence: str, n: int) -> np.ndarray:
    """Bool per frame k >= 1: the step ending at k has frame k-1 or k inside a degraded span."""
    from admbench.degrade.window import spans_mask

    bad = spans_mask(n, frames[sequence])
    steps = np.zeros(n, bool)
    steps[1:] = bad[1:] | bad[:-1]
    return steps


def _weights(folder: Path, sequence: str, branch: str, sensor: str) -> np.ndarray:
    import pyarrow.parquet as pq

    return pq.read_table((folder / "router_weights" / sequence).with_suffix(".parquet")).column(
        f"{branch}/{sensor}").to_numpy()


def _drift(folder: Path, sequences: Sequence[str]) -> dict[str, float]:
    from admbench.eval.evaluate import evaluate
    from admbench.eval.metrics import ROUTING_SUMMARY, summary
    from admbench.eval.trajectory_io import load_ground_truth, load_predictions

    res = evaluate(load_predictions(folder / "trajectories", list(sequences)),
                   load_ground_truth(folder / "ground_truth"))
    return summary(res, ROUTING_SUMMARY)


def weight_summary(clean: Path, degraded: Path, sequences: Sequence[str], sensor: str) -> dict[str, dict]:
    """Per branch: the sensor's mean weight on the degraded steps, clean vs degraded, and on the steps between."""
    record = json.loads((degraded / "predict_summary.json").read_text())["test_degradation"]["frames"]
    out = {}
    for branch in ("translation", "rotation"):
        w_clean, w_bad, w_between = [], [], []
        for q in sequences:
            wc, wd = _weights(clean, q, branch, sensor), _weights(degraded, q, branch, sensor)
            bad = degraded_steps(record, q, len(wc))
            good = ~bad
            good[0] = False                      # no step ends at frame 0
            w_clean.append(wc[bad])
            w_bad.append(wd[bad])
            w_between.append(wd[good])
        c, d = float(np.mean(np.concatenate(w_clean))), float(np.mean(np.concatenate(w_bad)))
        out[branch] = {"clean": c, "degraded": d, "ratio": d / c if c > 0 else math.nan,
                       "between_spans": float(np.mean(np.concatenate(w_between)))}
    return out


def plot_fig5(path: Path, clean: Path, degraded: Path, sequence: str, title: str) -> Path:
    """Router weights along one sequence, both branches, degraded spans shaded (the paper's Fig. 5 style)."""
    import pyarrow.parquet as pq

    from admbench.eval.plots import plot_router_weights

    spans = json.loads((degraded / "predict_summary.json").read_text())["test_degradation"]["frames"][sequence]
    columns = pq.read_schema((degraded / "router_weights" / sequence).with_suffix(".parquet")).names
    sensors = [c.split("/", 1)[1] for c in columns if c.startswith("translation/")]
    branches = ("translation", "rotation")
    weights = {b: {s: _weights(degraded, sequence, b, s) for s in sensors} for b in branches}
    reference = {b: {s: _weights(clean, sequence, b, s) for s in sensors} for b in branches}
    return plot_router_weights(path, weights, title, reference=reference, spans=spans, height=4.8, line_width=1.3,
                               title_size=9, xlabel="frame (shaded: degraded; dotted: the same model on the clean "
                                                    "sequence)")


def run_routing_experiment(store: Path, out: Path, *, train_sequences: Sequence[str], test_sequences: Sequence[str],
                           setup: RoutingSetup = RoutingSetup(), init_from: Path | None = None,
                           clean_run: Path | None = None, test_store: Path | None = None,
                           device: str | None = None, clean_predictions: Path | None = None,
                           clean_checkpoint: str = "latest", log: Callable[[str], None] = print) -> dict:
    """Train (or reuse) both models, predict clean and degraded, write ``out/routing.json`` and the plot.

    ``clean_run``: an already trained run to use as the clean-trained model (e.g. the demo's fine-tune);
    ``init_from``: initialise the trained model(s) from this run (pretraining); ``test_store``: the store
    of the held-out sequences when they are not in ``store`` (a separately built test split);
    ``clean_predictions``: ``clean_run``'s own clean prediction of the test sequences, used instead of predicting again;
    ``clean_checkpoint``: which of ``clean_run``'s checkpoints predicts (latest, best; the twin predicts its latest).
    """
    from admbench.checkpoints.files import load_checkpoint
    from admbench.config import load_sections
    from admbench.degrade.window import Degradation
    from admbench.predict.run import run_prediction
    from admbench.train.epoch_summary import describe_epoch
    from admbench.train.request import TrainingRequest
    from admbench.train.run import run_training

    store, out = Path(store), Path(out)
    test_store = Path(test_store) if test_store else store
    refuse_overlap(out, [store, test_store, init_from, clean_run, clean_predictions])   # before any training
    deg = Degradation.parse(setup.degrade)
    if deg.sensor not in _sensor_list(setup):
        raise ConfigError(f"routing experiment: {deg} degrades {deg.sensor}, which {setup.sensors} does not use")
    runs = {"degradation-trained": out / "runs" / "degradation_trained"}
    runs["clean-trained"] = Path(clean_run) if clean_run else out / "runs" / "clean_trained"
    for name, run_dir in runs.items():
        if name == "clean-trained" and clean_run:
            continue
        done = load_checkpoint(run_dir)["epoch"] if (run_dir / "checkpoints" / "latest").is_file() else 0
        if done >= setup.epochs:
            log(f"      {name} model: already trained, reused")
            continue
        sections = load_sections(setup.config, setup.config_overrides(name == "degradation-trained"))
        log(f"      training the {name} model ({setup.sensors}, {setup.epochs} epochs"
            + (f", {deg} on {setup.degrade_prob:.0%} of the windows)" if name == "degradation-trained" else ")"))
        run_training(sections, TrainingRequest(
            run_dir=run_dir, stores=[store], train_sequences=list(train_sequences), val_sequences=[],
            resume=done > 0, overwrite=done == 0 and run_dir.exists(), epochs=setup.epochs, progress=False,
            init_from=init_from if not done else None, device=device,
            on_epoch=lambda r: log(f"        {describe_epoch(r)}")))
    result = {"setup": asdict(setup), "store": str(store), "test_store": str(test_store),
              "train_sequences": list(train_sequences), "test_sequences": list(test_sequences), "models": {}}
    for name, run_dir in runs.items():
        folders = {}
        for condition, spec in (("clean", ()), ("degraded", (setup.degrade,))):
            folder = out / "predictions" / name.replace("-", "_") / condition
            if name == "clean-trained" and condition == "clean" and clean_run and clean_predictions:
                folder = Path(clean_predictions)
            if not (folder / "predict_summary.json").is_file():
                run_prediction(run_dir, [test_store], folder, sequences=list(test_sequences), plots=False,
                               which=clean_checkpoint if name == "clean-trained" and clean_run else "latest",
                               device=device or default_of(TrainConfig, "device"),
                               degrade=spec, degrade_span=setup.span if spec else None)
            folders[condition] = folder
        result["models"][name] = {
            "run": str(run_dir),
            "weights": weight_summary(folders["clean"], folders["degraded"], test_sequences, deg.sensor),
            "drift": {c: _drift(f, test_sequences) for c, f in folders.items()}}
        if name == "degradation-trained":
            result["plot"] = str(plot_fig5(out / "routing_fig5.png", folders["clean"], folders["degraded"],
                                           test_sequences[0],
                                           f"router weights, {test_sequences[0]}, {deg} on shaded spans "
                                           f"(model trained with it on {setup.degrade_prob:.0%} of windows)"))
    result["headline"] = headline(result, deg.sensor)
    write_text_atomic(out / "routing.json", json_io.dumps(result, indent=2))
    for line in report_lines(result):
        log(line)
    return result


def _sensor_list(setup: RoutingSetup) -> list[str]:
    from admbench.config import load_sections

    return list(load_sections(setup.config, [f"model.sensors={setup.sensors}"]).model.sensors)


def headline(result: dict, sensor: str) -> dict:
    """The numbers that answer the question: weight ratios, and how far degradation moves each model's drift."""
    trained, clean = result["models"]["degradation-trained"], result["models"]["clean-trained"]
    gap = lambda m, key: m["drift"]["degraded"][key] - m["drift"]["clean"][key]  # noqa: E731
    return {"sensor": sensor,
            "weight_ratio": {b: trained["weights"][b]["ratio"] for b in ("translation", "rotation")},
            "weight_ratio_clean_trained": {b: clean["weights"][b]["ratio"] for b in ("translation", "rotation")},
            "t_rel_gap_percent": {n: gap(m, "t_rel_percent") for n, m in (("degradation-trained", trained),
                                                                           ("clean-trained", clean))},
            "ate_gap_m": {n: gap(m, "ate_raw_m") for n, m in (("degradation-trained", trained),
                                                               ("clean-trained", clean))}}


def report_lines(result: dict) -> list[str]:
    h = result["headline"]
    lines = [f"      {h['sensor']} router weight on degraded steps ({result['setup']['degrade']}), clean -> degraded:"]
    for name, m in result["models"].items():
        text = ", ".join(f"{b} {w['clean']:.3f} -> {w['degraded']:.3f} (x{w['ratio']:.2f})"
                         for b, w in m["weights"].items())
        d = m["drift"]
        lines.append(f"      {name:>20}: {text}; t_rel {d['clean']['t_rel_percent']:.2f} % clean, "
                     f"{d['degraded']['t_rel_percent']:.2f} % degraded")
    return lines

