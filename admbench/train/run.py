"""From a config and stores to a trained run folder, and from a checkpoint to predictions.

This is the glue the CLI and the demo share: dataset construction from the config's `train:` and
`data:` sections, the validation callback (whole-sequence prediction scored by the eval stage),
and writing predictions (KITTI trajectories, router weights, plots).
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch

from admbench.errors import AdmbenchError
from admbench.models.build import model_from_config
from admbench.train.checkpoint import load_checkpoint
from admbench.train.data import Augment, WindowDataset
from admbench.train.predict import SequencePrediction, plot_router_weights, predict_sequence, write_router_weights
from admbench.train.trainer import TrainResult, train

log = logging.getLogger(__name__)


def _split_sequences(paths: Sequence[Path], wanted: str) -> list[str] | None:
    """Sequences whose `split` attribute is ``wanted``; None (= all) when no sequence has a split."""
    from admbench.store import open_store

    names, any_split = [], False
    for p in paths:
        store = open_store(p)
        for name in store.sequences():
            split = store[name].attrs.get("split")
            any_split |= split is not None
            if split == wanted:
                names.append(name)
    return names if any_split else None


def make_dataset(cfg: dict[str, Any], stores: Sequence[Path], sequences: Sequence[str] | None,
                 augment: bool) -> WindowDataset:
    """Windows of the config's length/stride over ``stores`` for the model's sensors."""
    from admbench.models.config import ModelConfig

    sensors = ModelConfig.from_dict(cfg["model"]).sensors
    tcfg, dcfg = cfg["train"], cfg.get("data") or {}
    return WindowDataset(stores, sensors, window=int(tcfg["window"]), stride=int(tcfg.get("stride", 1)),
                         sequences=sequences, augment=Augment.from_config(dcfg.get("augment")) if augment else None,
                         seed=int(tcfg.get("seed", 0)), motion_frame=str(dcfg.get("motion_frame", "body")))


def predict_all(model: torch.nn.Module, data: WindowDataset, window: int) -> list[SequencePrediction]:
    """Predict every sequence of a dataset."""
    return [predict_sequence(model, data, si, name, window) for si, name in data.sequence_names]


def score(preds: list[SequencePrediction]) -> dict[str, float]:
    """Validation metrics through the eval stage (pooled drift; mean of per-sequence ATE / RPE)."""
    from admbench.eval.evaluate import evaluate

    res = evaluate({p.name: p.poses for p in preds}, {p.name: p.gt for p in preds})
    seqs = list(res.sequences.values())
    mean = lambda vals: float(np.mean(vals)) if vals else math.nan  # noqa: E731
    return {
        "ate_raw_m": mean([s.ate_raw["rmse"] for s in seqs]),
        "ate_aligned_m": mean([s.ate_aligned["rmse"] for s in seqs if s.ate_aligned]),
        "rpe_translation_m": mean([s.rpe["translation"]["rmse"] for s in seqs]),
        "rpe_rotation_deg": mean([s.rpe["rotation"]["rmse"] for s in seqs]),
        "t_rel_percent": res.pooled_drift.t_rel_percent,
        "r_rel_deg_per_100m": res.pooled_drift.r_rel_deg_per_100m,
        "drift_segments": res.pooled_drift.count,
    }


def run_training(cfg: dict[str, Any], run_dir: Path, *, stores: Sequence[Path], val_stores: Sequence[Path] = (),
                 train_sequences: Sequence[str] | None = None, val_sequences: Sequence[str] | None = None,
                 resume: bool = False, init_from: Path | None = None, epochs: int | None = None,
                 progress: bool = True, on_epoch=None) -> TrainResult:
    """Train per ``cfg`` on ``stores``; validate each epoch on ``val_stores`` (default: the same stores).

    With ``resume`` the run's own checkpointed config is used (``cfg`` is ignored) and ``epochs`` may
    extend it; the model is built after seeding, so two runs of one config start from the same weights.
    """
    stores = [Path(s) for s in stores]
    val_stores = [Path(s) for s in val_stores] or stores
    if train_sequences is None:
        train_sequences = _split_sequences(stores, "train")
    if val_sequences is None:
        val_sequences = _split_sequences(val_stores, "test")
    if resume:
        cfg = load_checkpoint(run_dir)["config"]
    if epochs is not None:
        cfg = {**cfg, "train": {**cfg["train"], "epochs": int(epochs)}}
    train_set = make_dataset(cfg, stores, train_sequences, augment=True)
    val_set = make_dataset(cfg, val_stores, val_sequences, augment=False) if val_sequences != [] else None
    torch.manual_seed(int(cfg["train"].get("seed", 0)))
    model, loss = model_from_config(cfg)
    window = int(cfg["train"]["window"])
    validate = None
    if val_set is not None and len(val_set.sequence_names):
        validate = lambda m, epoch: score(predict_all(m, val_set, window))  # noqa: E731
    log.info("training on %d windows (%d sequences), validating on %d sequences", len(train_set),
             len(train_set.sequence_names), len(val_set.sequence_names) if val_set else 0)

    return train(cfg, run_dir, model=model, loss_fn=loss, train_set=train_set, validate=validate, resume=resume,
                 init_from=init_from, progress=progress, on_epoch=on_epoch)


def load_model(checkpoint: Path) -> tuple[torch.nn.Module, dict[str, Any], dict[str, Any]]:
    """Model with the checkpoint's weights and config; a config mismatch is a clear error."""
    ckpt = load_checkpoint(checkpoint)
    cfg = ckpt["config"]
    model, _ = model_from_config(cfg)
    try:
        model.load_state_dict(ckpt["model"])
    except RuntimeError as exc:
        raise AdmbenchError(f"{ckpt['path']}: weights do not fit the model its config describes: "
                            f"{str(exc).splitlines()[0]}") from exc
    model.eval()
    return model, cfg, ckpt


def run_prediction(checkpoint: Path, stores: Sequence[Path], out_dir: Path, *,
                   sequences: Sequence[str] | None = None, plots: bool = True, degrade: Sequence[str] = (),
                   degrade_span: int | None = None) -> list[SequencePrediction]:
    """Predict whole sequences into ``out_dir``.

    Writes `trajectories/<seq>.txt` (KITTI format; a `/` in a sequence name is a subfolder, as the eval
    stage reads it), `ground_truth/<seq>.txt` beside it, and `router_weights/<seq>.parquet|csv|png`, so that
    `admbench eval OUT/trajectories --gt OUT/ground_truth` scores the run. ``degrade`` (SENSOR=KIND[:LEVEL])
    feeds degraded sensors, on every frame or on every other ``degrade_span`` frames; recorded in the summary.
    """
    from admbench.train.degrade import for_prediction
    from admbench.eval.trajectory_io import prediction_file, write_kitti

    model, cfg, _ = load_model(checkpoint)
    data = make_dataset(cfg, [Path(s) for s in stores], sequences, augment=False)
    data.test_degradations, degradation = for_prediction(data, degrade, degrade_span)
    preds = predict_all(model, data, int(cfg["train"]["window"]))
    out_dir = Path(out_dir)
    for p in preds:
        write_kitti(prediction_file(out_dir / "trajectories", p.name), p.poses)
        write_kitti(prediction_file(out_dir / "ground_truth", p.name), p.gt)
        weights = (out_dir / "router_weights" / p.name).with_suffix(".parquet")
        write_router_weights(weights, p)
        if plots:
            plot_router_weights(weights.with_suffix(".png"), p)
    frames = sum(len(p.poses) - 1 for p in preds)
    seconds = sum(p.seconds for p in preds)
    summary = {"checkpoint": str(checkpoint), "sequences": [p.name for p in preds], "frames": frames,
               "seconds": seconds, "frames_per_s": frames / seconds if seconds else math.nan,
               "training_augment": (cfg.get("data") or {}).get("augment") or {}, "test_degradation": degradation}
    (out_dir / "predict_summary.json").write_text(json.dumps(summary, indent=2))
    return preds
