"""`admbench demo`: the whole pipeline on an embedded default, in minutes on a CPU.

Synthesises small datasets in the real KITTI (and CARLA-Loc) layouts, preprocesses them into stores,
trains the tiny ADM-Fusion configuration, predicts the held-out sequences, and writes the paper's tables
(measured rows next to the paper's reported ones), plots and a summary into one folder. Every step
skips work that a previous, interrupted run already finished, so re-running resumes.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from admbench.errors import AdmbenchError


@dataclass(frozen=True)
class DemoSettings:
    """Sizes of the embedded default (all small enough for 2 CPU cores)."""

    seed: int = 0
    kitti_train: tuple[str, ...] = ("00", "01")
    kitti_test: tuple[str, ...] = ("05", "07", "10")
    kitti_frames: int = 220  #: per sequence; > 100 m of path so KITTI drift has segments
    image_size: tuple[int, int] = (310, 94)  #: synthetic camera (w, h), KITTI's 1241x376 / 4
    lidar_beams: int = 32
    lidar_columns: int = 512
    store_lidar_hw: tuple[int, int] = (32, 256)
    store_rgb_hw: tuple[int, int] = (64, 192)
    config: str = "tiny"
    sensors: str = "LVIO"
    epochs: int = 12
    workers: int = 2

    @classmethod
    def quick(cls) -> "DemoSettings":
        """A smaller run for tests."""
        return cls(kitti_train=("00",), kitti_test=("05",), kitti_frames=160, epochs=2, image_size=(208, 63),
                   store_rgb_hw=(48, 160), lidar_columns=384, store_lidar_hw=(32, 192))


def _check_settings(out: Path, s: DemoSettings) -> None:
    """Reuse of finished steps is only sound for the same settings: refuse a folder made with others."""
    path = out / "demo_settings.json"
    mine = json.loads(json.dumps(asdict(s)))
    if path.is_file():
        theirs = json.loads(path.read_text())
        if theirs != mine:
            diff = ", ".join(f"{k}: {theirs.get(k)!r} there, {v!r} now" for k, v in mine.items() if theirs.get(k) != v)
            raise AdmbenchError(f"{out}: holds a demo run with other settings ({diff}); use a new folder")
    else:
        path.write_text(json.dumps(mine, indent=2))


def _step(log: Callable[[str], None], i: int, n: int, text: str) -> float:
    log(f"[{i}/{n}] {text}")
    return time.perf_counter()


def run_demo(out: Path, settings: DemoSettings | None = None, log: Callable[[str], None] = print) -> dict[str, Any]:
    """Run the demo into ``out``; returns the summary also written to ``out/summary.json``."""
    from admbench.config import load_config
    from admbench.eval.trajectory_io import prediction_file, write_kitti
    from admbench.preprocess.base import open_dataset
    from admbench.preprocess.pipeline import run_preprocess
    from admbench.store import open_store
    from admbench.synth import generate_kitti
    from admbench.train import baselines
    from admbench.train.checkpoint import load_checkpoint
    from admbench.train.run import run_prediction, run_training

    s = settings or DemoSettings()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _check_settings(out, s)
    n = 6
    timings: dict[str, float] = {}

    t = _step(log, 1, n, f"synthesising KITTI-layout data: sequences {', '.join(s.kitti_train + s.kitti_test)}, "
              f"{s.kitti_frames} frames each")
    raw = out / "raw" / "kitti"
    if not (raw / "synth.yaml").is_file():
        generate_kitti(raw, sequences=s.kitti_train + s.kitti_test, frames=s.kitti_frames, seed=s.seed,
                       image_size=s.image_size, lidar_beams=s.lidar_beams, lidar_columns=s.lidar_columns,
                       overwrite=True)
    else:
        log("      already there, reused")
    timings["synth_kitti_s"] = time.perf_counter() - t

    t = _step(log, 2, n, "preprocessing into a Zarr store (LiDAR vertex/normal images, RGB, IMU windows, poses)")
    store = out / "stores" / "kitti.zarr"
    if not (store.exists() and open_store(store, allow_incomplete=True).complete):
        spec = open_dataset("kitti", raw / "odometry" / "dataset", raw_root=raw / "raw")
        params = {"lidar": {"height": s.store_lidar_hw[0], "width": s.store_lidar_hw[1]},
                  "rgb": {"height": s.store_rgb_hw[0], "width": s.store_rgb_hw[1]}}
        run_preprocess(spec, store, params, workers=s.workers, resume=True, progress=False)
    else:
        log("      already there, reused")
    timings["preprocess_kitti_s"] = time.perf_counter() - t

    t = _step(log, 3, n, f"training the {s.config} ADM-Fusion ({s.sensors}) for {s.epochs} epochs "
              f"on {', '.join(s.kitti_train)}")
    run_dir = out / "runs" / f"kitti_{s.sensors.lower()}"
    cfg = load_config(s.config, [f"model.sensors={s.sensors}", f"train.seed={s.seed}"])
    done = 0
    if (run_dir / "checkpoints" / "latest").is_file():
        done = load_checkpoint(run_dir)["epoch"]
    if done < s.epochs:
        run_training(cfg, run_dir, stores=[store], train_sequences=list(s.kitti_train),
                     val_sequences=list(s.kitti_test), resume=done > 0, epochs=s.epochs, progress=False)
    else:
        log("      already trained, reused")
    timings["train_s"] = time.perf_counter() - t

    t = _step(log, 4, n, f"predicting held-out sequences {', '.join(s.kitti_test)}")
    pred_dir = out / "predictions" / f"kitti_{s.sensors.lower()}"
    preds = run_prediction(run_dir, [store], pred_dir, sequences=list(s.kitti_test))
    gt_dir = pred_dir / "ground_truth"
    opened = open_store(store)
    mean_step = baselines.mean_motion([opened[q].read("pose") for q in s.kitti_train])
    for p in preds:
        write_kitti(prediction_file(out / "predictions" / "zero_motion", p.name), baselines.zero_motion(p.gt))
        write_kitti(prediction_file(out / "predictions" / "constant_velocity", p.name),
                    baselines.constant_velocity(p.gt, mean_step))
    frames = sum(len(p.poses) - 1 for p in preds)
    timings["predict_s"] = time.perf_counter() - t
    timings["predict_frames_per_s"] = frames / max(sum(p.seconds for p in preds), 1e-9)

    t = _step(log, 5, n, "evaluating (evo ATE/RPE, KITTI devkit t_rel/r_rel) and writing the paper's tables")
    results = _evaluate_methods(out, s, pred_dir, gt_dir)
    spec_path = _write_spec(out, s, pred_dir, gt_dir)
    from admbench.cli.main import main as cli

    code = cli(["eval", "--table", str(spec_path), "--out", str(out / "tables"), "--plot", str(out / "plots")])
    if code != 0:
        raise AdmbenchError(f"rendering the tables from {spec_path} failed (exit {code})")
    timings["eval_s"] = time.perf_counter() - t

    _step(log, 6, n, "summary")
    summary = {"settings": asdict(s), "results": results, "timings": timings,
               "paths": {"raw": str(raw), "store": str(store), "run": str(run_dir), "predictions": str(pred_dir),
                         "tables": str(out / "tables"), "plots": str(out / "plots")}}
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    for method, r in results.items():
        log(f"      {method:>18}: t_rel {r['t_rel_percent']:7.2f} %  r_rel {r['r_rel_deg_per_100m']:7.2f} deg/100m"
            f"  ATE {r['ate_raw_m']:6.2f} m  ATE* {r['ate_aligned_m']:6.2f} m")
    log(f"tables: {out / 'tables'}   plots: {out / 'plots'}   summary: {out / 'summary.json'}")
    return summary


def _evaluate_methods(out: Path, s: DemoSettings, pred_dir: Path, gt_dir: Path) -> dict[str, dict[str, float]]:
    """Pooled drift and mean ATE of the model and the two baselines on the held-out sequences."""
    from admbench.eval.evaluate import evaluate
    from admbench.eval.trajectory_io import load_ground_truth, load_predictions

    gt = load_ground_truth(gt_dir)
    folders = {f"ADM-Fusion {s.sensors}": pred_dir / "trajectories", "zero motion": out / "predictions" / "zero_motion",
               "constant velocity": out / "predictions" / "constant_velocity"}
    results = {}
    for method, folder in folders.items():
        res = evaluate(load_predictions(folder, list(s.kitti_test)), gt)
        results[method] = {
            "t_rel_percent": res.pooled_drift.t_rel_percent,
            "r_rel_deg_per_100m": res.pooled_drift.r_rel_deg_per_100m,
            "drift_segments": res.pooled_drift.count,
            "ate_raw_m": res.mean_over_sequences(lambda q: q.ate_raw["rmse"]),
            "ate_aligned_m": res.mean_over_sequences(lambda q: q.ate_aligned["rmse"]),
        }
    return results


def _write_spec(out: Path, s: DemoSettings, pred_dir: Path, gt_dir: Path) -> Path:
    """The results spec of the demo's tables (paths relative to the spec file)."""
    rel = lambda p: str(Path(p).relative_to(out))  # noqa: E731
    cols = {c: (c if c in s.kitti_test else s.kitti_test[0]) for c in ("05", "07", "10")}
    rows = [{"table": "kitti_drift", "method": f"ADM-Fusion tiny (measured, synthetic)", "config": s.sensors,
             "predictions": rel(pred_dir / "trajectories"), "gt": rel(gt_dir), "sequences": cols},
            {"table": "kitti_drift", "method": "constant velocity (measured, synthetic)", "config": s.sensors,
             "predictions": rel(out / "predictions" / "constant_velocity"), "gt": rel(gt_dir), "sequences": cols}]
    path = out / "results_spec.yaml"
    path.write_text(yaml.safe_dump({"spec_version": 1, "rows": rows}, sort_keys=False))
    return path
