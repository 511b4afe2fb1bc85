"""From a checkpoint and stores to a complete prediction folder: `run_prediction`."""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from pathlib import Path

from admbench.checkpoints.files import BEST, LATEST, resolve_checkpoint
from admbench.config.fields import default_of
from admbench.config.train import TrainConfig
from admbench.device import resolve_device
from admbench.errors import AdmbenchError
from admbench.eval.trajectory_io import prediction_file, write_kitti
from admbench.output_paths import output_file
from admbench.predict import folder as pf
from admbench.predict.model import check_input_shapes, load_model
from admbench.predict.request import prediction_request
from admbench.predict.router_weights import plot_router_weights, write_router_weights
from admbench.predict.stitch import SequencePrediction, predict_all
from admbench.predict.validation_record import validation_overlap, validation_rule
from admbench.seed_sets import read_seed_set
from admbench.windows.from_config import make_dataset

log = logging.getLogger(__name__)


def run_prediction(checkpoint: Path, stores: Sequence[Path], out_dir: Path, *,
                   sequences: Sequence[str] | None = None, plots: bool = True,
                   device: str | None = default_of(TrainConfig, "device"),
                   which: str = LATEST, degrade: Sequence[str] = (),
                   degrade_span: int | None = None, overwrite: bool = False,
                   say: Callable[[str], None] | None = None) -> list[SequencePrediction]:
    """Predict whole sequences into ``out_dir`` on ``device``; a run folder gives its ``which`` checkpoint.

    Writes `trajectories/<seq>.txt` (KITTI format; a `/` in a sequence name is a subfolder, as the eval
    stage reads it), `ground_truth/<seq>.txt` beside it, and `router_weights/<seq>.parquet|csv|png`, so that
    `admbench eval OUT` scores the run. ``degrade`` (SENSOR=KIND[:LEVEL]) feeds degraded sensors, on every
    frame or on every other ``degrade_span`` frames; recorded in the summary.

    ``out_dir`` is a prediction folder (`admbench.predict.folder`): its marker is written before any
    other file and its completion record `predict_summary.json` (checkpoint identity, stores, sequences,
    pose counts) after every other. A folder holding another prediction (or anything admbench did not
    write) is refused; ``overwrite`` deletes an earlier prediction folder there first. ``say`` gets a
    progress line per predicted sequence (default: the log).
    """
    from admbench.degrade.window import for_prediction

    refuse_seed_set(checkpoint)
    run_dir = _run_of(Path(checkpoint))
    given = checkpoint
    checkpoint = resolve_checkpoint(checkpoint, which)
    model, sections, ckpt = load_model(checkpoint)
    data = make_dataset(sections, [Path(s) for s in stores], sequences, augment=False,
                        statistics=(ckpt.get("inputs") or {}).get("statistics"))
    check_input_shapes(ckpt, data, ", ".join(str(s) for s in stores))
    overlap = validation_overlap(run_dir, data) if run_dir is not None and Path(given).is_dir() else []
    if which == BEST and overlap:
        raise AdmbenchError(f"{given}: its `best` checkpoint was chosen on validation frames of {', '.join(overlap)}, "
                            f"which this prediction scores ({validation_rule(run_dir)}); predict with --checkpoint "
                            f"latest or an epoch number, or name the file {checkpoint} to use it anyway")
    model.to(resolve_device(device, option="--device"))
    data.test_degradations, degradation = for_prediction(data, degrade, degrade_span)
    request = prediction_request(checkpoint, ckpt, data, degrade, degrade_span)
    out_dir = pf.prepare(out_dir, request, overwrite=overwrite, inputs=[checkpoint, *stores])
    preds = predict_all(model, data, sections.train.window, say=say or log.info)
    targets = {p.name: _outputs(out_dir, p.name, plots) for p in preds}   # every path checked before any write
    for p in preds:
        traj, gt, weights = targets[p.name][:3]
        write_kitti(traj, p.poses)
        write_kitti(gt, p.gt)
        write_router_weights(weights, p)
        if plots:
            plot_router_weights(weights.with_suffix(".png"), p)
    frames = sum(len(p.poses) - 1 for p in preds)
    seconds = sum(p.seconds for p in preds)
    summary = {"checkpoint": str(checkpoint), "checkpoint_identity": request["checkpoint"],
               "stores": request["stores"], "sequences": [p.name for p in preds],
               "poses": {p.name: len(p.poses) for p in preds}, "frames": frames,
               "seconds": seconds, "frames_per_s": frames / seconds if seconds else None,
               "checkpoint_selection": {"which": str(which) if Path(given).is_dir() else "named file",
                                        "validation": validation_rule(run_dir) if run_dir is not None else None},
               "training_augment": (sections.to_dict().get("data") or {}).get("augment") or {},
               "test_degradation": degradation,
               "request": request["identity"], "sha256": pf.content_digests(out_dir, [p.name for p in preds])}
    pf.write_record(out_dir, summary)   # last: the folder is complete from here on
    return preds


def _outputs(out_dir: Path, sequence: str, plots: bool) -> list[Path]:
    """The files a sequence's prediction writes inside ``out_dir`` (trajectory, ground truth, router weights
    .parquet, then .csv and .png), each refused when a link inside the folder would lead it elsewhere."""
    weights = (Path("router_weights") / sequence).with_suffix(".parquet")
    relative = [prediction_file(pf.TRAJECTORIES, sequence), prediction_file(pf.GROUND_TRUTH, sequence), weights,
                weights.with_suffix(".csv"), *([weights.with_suffix(".png")] if plots else [])]
    return [output_file(out_dir, r) for r in relative]


def _run_of(path: Path) -> Path | None:
    """The run folder a checkpoint argument belongs to (the folder, its checkpoints/, or a file in there)."""
    for folder in (path, path.parent, path.parent.parent):
        if (folder / "checkpoints").is_dir():
            return folder
    return None


def refuse_seed_set(path: Path) -> None:
    """A training seed set is not one checkpoint: say so instead of 'no latest pointer'."""
    if Path(path).is_dir() and read_seed_set(path) is not None:
        raise AdmbenchError(f"{path}: is a training seed set, not one run; `admbench predict {path} STORE OUT` "
                            "predicts every seed (admbench.predict.seed_set.predict_seed_set)")
