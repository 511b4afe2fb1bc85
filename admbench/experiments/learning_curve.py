"""Learning curves: the same recipe trained at several budgets and seeds, scored on held-out drives.

A single training run's loss says little about what a model learnt; a curve of held-out drift against the
samples it saw (and the wall time it took), drawn with what the inputs permit -- KISS-ICP on the same drives
and the gyro's rotation floor (`gyro_floor`: the gyro's rotation composed with ground-truth translation, not a
method) -- says whether more budget would help and how far the recipe is from its inputs' limit. Each budget is
its own run (`train.epochs` = the budget, so a schedule anneals over it), validated held in, and predicted with
its latest checkpoint; ``OUT/learning_curve.json`` is the record, ``OUT/learning_curve.png`` the plot.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from admbench.atomic import write_text_atomic
from admbench.errors import ConfigError
from admbench.output_paths import refuse_overlap

RESULT_FILE = "learning_curve.json"
PLOT_FILE = "learning_curve.png"


@dataclass(frozen=True)
class CurveSetup:
    """The recipe and the grid: budgets in epochs, training seeds."""

    config: str = "tiny"
    overrides: tuple[str, ...] = ()
    budgets: tuple[int, ...] = (1, 2, 4)
    seeds: tuple[int, ...] = (0,)
    init_from: str | None = None
    train_sequences: tuple[str, ...] | None = None
    test_sequences: tuple[str, ...] = ()
    references: dict[str, dict[str, float]] = field(default_factory=dict)   #: name -> {t_rel, r_rel}

    def __post_init__(self) -> None:
        if not self.budgets or any(int(b) < 1 for b in self.budgets):
            raise ConfigError(f"--budgets: positive epoch counts, got {list(self.budgets)}")
        if not self.test_sequences:
            raise ConfigError("--test-sequences: give at least one held-out sequence")


def gyro_floor(store: Path, sequences: Sequence[str]) -> dict[str, float]:
    """Pooled t_rel / r_rel of the gyro's rotation (16 samples per step integrated, in the body axes by the store's
    calibration) composed with the ground-truth translation: the rotation the IMU permits, not a method."""
    from scipy.spatial.transform import Rotation

    from admbench.eval.evaluate import evaluate
    from admbench.eval.metrics import validation_summary
    from admbench.geometry.se3 import accumulate, relative_motions
    from admbench.windows.dataset import WindowDataset
    from admbench.windows.gyro_prior import gyro_rotations, imu_orientation_in_pose_frame

    data = WindowDataset([store], ["imu"], window=1, stride=1, sequences=list(sequences))
    est, gts = {}, {}
    for si, name in data.sequence_names:
        view = data.store(si)[name]
        gt = view.read("pose")
        valid = view.read("imu_valid").astype(bool) if "imu_valid" in view else np.ones(len(view), bool)
        r_pose_imu = imu_orientation_in_pose_frame(data.store(si).attrs.get("dataset"), dict(view.attrs))
        rot = gyro_rotations(view.read("imu")[1:], view.read("time"), valid[1:], r_pose_imu).astype(np.float64)
        rel = relative_motions(gt)
        rel[:, :3, :3] = Rotation.from_matrix(rot).as_matrix()   # float32 -> orthonormal float64
        est[name], gts[name] = accumulate(rel, gt[0]), gt
    m = validation_summary(evaluate(est, gts))
    return {"t_rel_percent": m["t_rel_percent"], "r_rel_deg_per_100m": m["r_rel_deg_per_100m"]}


def reference_scores(specs: Sequence[str], sequences: Sequence[str]) -> dict[str, dict[str, float]]:
    """``NAME=FOLDER`` prediction folders (trajectories/ + ground_truth/) scored on ``sequences``: reference lines."""
    from admbench.eval.evaluate import evaluate
    from admbench.eval.metrics import validation_summary
    from admbench.eval.trajectory_io import prediction_file, read_kitti

    out = {}
    for spec in specs:
        name, sep, folder = spec.partition("=")
        if not sep or not name or not folder:
            raise ConfigError(f"--reference {spec!r}: give NAME=PREDICTION_FOLDER")
        root = Path(folder)
        est = {q: read_kitti(prediction_file(root / "trajectories", q)).poses for q in sequences}
        gt = {q: read_kitti(prediction_file(root / "ground_truth", q)).poses for q in sequences}
        m = validation_summary(evaluate(est, gt))
        out[name] = {"t_rel_percent": m["t_rel_percent"], "r_rel_deg_per_100m": m["r_rel_deg_per_100m"]}
    return out


def _score(preds) -> dict[str, float]:
    from admbench.train.run import score

    m = score(preds)
    return {k: m[k] for k in ("t_rel_percent", "r_rel_deg_per_100m", "ate_raw_m")}


def run_learning_curve(store: Path, test_store: Path, out: Path, setup: CurveSetup,
                       log: Callable[[str], None] = print) -> dict[str, Any]:
    """Train every (budget, seed), score held-out, write the record and the plot; finished points are reused."""
    from admbench.checkpoints.files import load_checkpoint
    from admbench.config import load_sections
    from admbench.predict.run import run_prediction
    from admbench.train.request import TrainingRequest
    from admbench.train.run import run_training

    out = Path(out)
    refuse_overlap(out, [store, test_store, setup.init_from])
    out.mkdir(parents=True, exist_ok=True)
    points = []
    for seed in setup.seeds:
        for budget in sorted(set(int(b) for b in setup.budgets)):
            run = out / "runs" / f"e{budget:03d}-s{seed}"
            sections = load_sections(setup.config, [*setup.overrides, f"train.seed={seed}"])
            done = load_checkpoint(run)["epoch"] if (run / "checkpoints" / "latest").is_file() else 0
            if done < budget:
                log(f"training {budget} epoch(s), seed {seed} -> {run}")
                run_training(sections, TrainingRequest(
                    run_dir=run, stores=[store],
                    train_sequences=list(setup.train_sequences) if setup.train_sequences else None,
                    epochs=budget, progress=False, resume=done > 0, overwrite=done == 0 and run.exists(),
                    init_from=Path(setup.init_from) if setup.init_from and not done else None))
            history = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines() if line]
            samples = int(history[-1]["step"]) * sections.train.batch_size
            preds = run_prediction(run, [test_store], out / "predictions" / run.name,
                                   sequences=list(setup.test_sequences), plots=False, overwrite=True,
                                   say=lambda line: None)
            point = {"budget_epochs": budget, "seed": seed, "run": str(run), "samples": samples,
                     "train_seconds": sum(h["epoch_seconds"] for h in history), **_score(preds),
                     "fit": {k[len("fit/"):]: history[-1][k] for k in history[-1] if k.startswith("fit/")}}
            log(f"  {budget} epoch(s), seed {seed}: {samples} samples, t_rel {point['t_rel_percent']:.2f} %, "
                f"r_rel {point['r_rel_deg_per_100m']:.3f} deg/100 m")
            points.append(point)
    references = {"gyro floor (ground-truth translation)": gyro_floor(test_store, setup.test_sequences),
                  **setup.references}
    record = {"setup": asdict(setup), "store": str(store), "test_store": str(test_store), "points": points,
              "references": references}
    write_text_atomic(out / RESULT_FILE, json.dumps(record, indent=2, default=str))
    record["plot"] = str(plot_learning_curve(out / PLOT_FILE, points, references))
    return record


def plot_learning_curve(path: Path, points: list[dict], references: dict[str, dict[str, float]]) -> Path:
    """Held-out t_rel and r_rel against samples seen and training time, one marker per seed, reference lines.
    A link in the plot's place is replaced, not followed."""
    from admbench.eval.plots import _pyplot

    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex="col", layout="constrained")
    for row, (key, label) in enumerate((("t_rel_percent", "held-out t_rel (%)"),
                                        ("r_rel_deg_per_100m", "held-out r_rel (deg/100 m)"))):
        for col, (xkey, xlabel) in enumerate((("samples", "training samples seen"),
                                              ("train_seconds", "training + validation time (s)"))):
            ax = axes[row, col]
            for seed in sorted({p["seed"] for p in points}):
                mine = sorted((p for p in points if p["seed"] == seed), key=lambda p: p[xkey])
                ax.plot([p[xkey] for p in mine], [p[key] for p in mine], marker="o", label=f"seed {seed}")
            for i, (name, ref) in enumerate(references.items()):
                if ref.get(key) is not None and np.isfinite(ref[key]):
                    ax.axhline(ref[key], linestyle="--", color=f"C{i + 5}", label=name)
            for axis, values in (("x", [p[xkey] for p in points]), ("y", [p[key] for p in points])):
                if any(v is not None and np.isfinite(v) and v > 0 for v in values):   # else: nothing to draw
                    getattr(ax, f"set_{axis}scale")("log")
            ax.set_ylabel(label)
            ax.grid(True, which="both", alpha=0.3)
            if row == 1:
                ax.set_xlabel(xlabel)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Learning curve: held-out drift against budget")
    if path.is_symlink():
        path.unlink()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
