"""From a config and stores to a trained run folder, and from a checkpoint to predictions.

This is the glue the CLI and the demo share: dataset construction from the config's `train:` and
`data:` sections, the validation callback (whole-sequence prediction scored by the eval stage),
and writing predictions (KITTI trajectories, router weights, plots).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import torch

from admbench.config.fields import default_of
from admbench.config.sections import Sections
from admbench.config.train import TrainConfig
from admbench.device import resolve_device
from admbench.errors import AdmbenchError
from admbench.models.build import model_from_config
from admbench.store.splits import split_sequences as _split_sequences
from admbench.train.checkpoint import BEST, LATEST, load_checkpoint, resolve_checkpoint
from admbench.train.data import HeldInSplit, WindowDataset
from admbench.train.predict import (SequencePrediction, plot_router_weights, predict_sequence, trajectory_image,
                                    write_router_weights)
from admbench.train.trainer import TrainResult, train

log = logging.getLogger(__name__)


def warn_validation_on_training(stores: Sequence[Path], val_stores: Sequence[Path],
                                train_sequences: Sequence[str] | None) -> list[str]:
    """Warn (and return the names) when validation, left to its default on a store without a train/test split
    (a bag store, a store of one drive), would score sequences the model trains on."""
    from admbench.store import open_store

    def names(path: Path) -> list[str]:   # the sequence list only: the dataset verifies the stores
        return open_store(path, verify=False).sequences()

    trained = {(Path(p).resolve(), n) for p in stores for n in names(p)
               if train_sequences is None or n in train_sequences}
    both = sorted(n for p in val_stores for n in names(p) if (Path(p).resolve(), n) in trained)
    if both:
        log.warning("validating on sequences it also trains on (%s): the store has no train/test split; name them "
                    "with --train-sequences / --val-sequences (an empty --val-sequences '' validates on none)",
                    ", ".join(both))
    return both


def with_run_overrides(sections: Sections, epochs: int | None, device: str | None) -> Sections:
    """The sections with ``--epochs`` / ``--device`` applied (checked as the section checks a config value)."""
    changes = {**({"epochs": int(epochs)} if epochs is not None else {}),
               **({"device": str(device)} if device is not None else {})}
    return dataclasses.replace(sections, train=dataclasses.replace(sections.train, **changes)) if changes else sections


def make_dataset(cfg: Mapping[str, Any] | Sections, stores: Sequence[Path], sequences: Sequence[str] | None,
                 augment: bool, statistics: dict[str, Any] | None = None,
                 held_in: HeldInSplit | None = None) -> WindowDataset:
    """Windows of the config's length/stride over ``stores`` for the model's sensors (``held_in``: one part of
    every sequence, the training head or the validation tail)."""
    sections = Sections.from_config(cfg)
    train_cfg, data_cfg = sections.train, sections.data
    return WindowDataset(stores, list(sections.model.sensors), window=train_cfg.window, stride=train_cfg.stride,
                         sequences=sequences, augment=data_cfg.augment if augment else None, seed=train_cfg.seed,
                         motion_frame=data_cfg.motion_frame, statistics=statistics, cache_mb=train_cfg.cache_mb,
                         held_in=held_in)


def predict_all(model: torch.nn.Module, data: WindowDataset, window: int,
                say: Callable[[str], None] | None = None) -> list[SequencePrediction]:
    """Predict every sequence of a dataset; ``say`` gets one progress line per sequence (name, frames, rate)."""
    preds, names = [], data.sequence_names
    for k, (si, name) in enumerate(names, 1):
        t0 = time.perf_counter()
        preds.append(predict_sequence(model, data, si, name, window))
        if say is not None:
            frames = len(preds[-1].poses)
            say(f"predicted {name} ({k}/{len(names)}): {frames} poses, "
                f"{frames / max(time.perf_counter() - t0, 1e-9):.1f} frames/s")
    return preds


def score(preds: list[SequencePrediction]) -> dict[str, float]:
    """Validation metrics through the eval stage: every registered metric (pooled drift; mean of per-sequence
    ATE / RPE, a NaN kept so that a diverged model shows) and the drift segment count."""
    from admbench.eval.evaluate import evaluate
    from admbench.eval.metrics import validation_summary

    return validation_summary(evaluate({p.name: p.poses for p in preds}, {p.name: p.gt for p in preds}))


def run_training(cfg: dict[str, Any], run_dir: Path, *, stores: Sequence[Path], val_stores: Sequence[Path] = (),
                 train_sequences: Sequence[str] | None = None, val_sequences: Sequence[str] | None = None,
                 resume: bool = False, init_from: Path | None = None, epochs: int | None = None,
                 progress: bool = True, on_epoch=None, device: str | None = None,
                 overwrite: bool = False, changes: Mapping[str, Any] | None = None,
                 config_name: str | None = None, sections: Sections | None = None,
                 resolved_device: torch.device | None = None) -> TrainResult:
    """Train per ``cfg`` on ``stores``; validate each epoch on ``val_stores`` (default: the same stores).

    ``sections`` is ``cfg`` already parsed and ``resolved_device`` where ``device`` (else ``train.device``)
    runs, as the command line has them; a library caller may leave both out (parsed and resolved here, once).
    A resume without ``device`` trains where its own checkpointed config says.

    With ``resume`` the run's own checkpointed config is used (``cfg`` is only checked): ``device`` may move
    it, and ``changes`` (dotted key -> value, what the user named; ``epochs`` counts as ``train.epochs``) may
    change its lr, epochs and lr schedule from the next epoch on, recorded in `RUN/resume_changes.json`
    (`admbench.train.resume_changes`); a named change of any other key is refused. The model is built after
    seeding, so two runs of one config start from the same weights. ``config_name`` (the bundled name or
    file the config came from) is written into a new run's marker, for `admbench runs`.

    ``run_dir`` gets the ownership marker of a run and is locked for the whole run (`RunFolder`): an existing
    non-empty folder needs ``resume`` (continue it) or ``overwrite`` (clear it first; refused for a folder that
    is not an admbench run or that holds one of the stores or ``init_from``).
    """
    from admbench.train.run_folder import RunFolder, on_rank0
    from admbench.train.trainer import _dist_info, check_init_compatible

    stores = [Path(s) for s in stores]
    val_stores = [Path(s) for s in val_stores] or stores
    # a typo (or --epochs out of range) is an error even on resume
    sections = with_run_overrides(Sections.from_config(cfg if sections is None else sections), epochs,
                                  device)
    if resolved_device is None and (device is not None or not resume):
        resolved_device = resolve_device(sections.train.device)
    init_ckpt = None
    if init_from is not None and not resume:
        init_ckpt = load_checkpoint(init_from)
        init_ckpt["source"] = str(init_from)  # named as given (a run folder or a file) in init_from.json
        check_init_compatible(cfg, init_ckpt)
    rank, world = _dist_info()
    folder = RunFolder(run_dir, resume=resume, overwrite=overwrite, enabled=rank == 0,
                       inputs=[*stores, *val_stores, init_from, init_ckpt["path"] if init_ckpt else None],
                       marker_info={"config": config_name} if config_name else None)
    on_rank0(folder.prepare, rank, world)
    try:
        return _run_training_in(folder, cfg, run_dir, stores=stores, val_stores=val_stores,
                                train_sequences=train_sequences, val_sequences=val_sequences, resume=resume,
                                init_ckpt=init_ckpt, epochs=epochs, progress=progress,
                                on_epoch=on_epoch, device=device, changes=changes, sections=sections,
                                resolved_device=resolved_device)
    finally:
        folder.release()


def _run_training_in(folder, cfg: dict[str, Any], run_dir: Path, *, stores: list[Path], val_stores: list[Path],
                     train_sequences: Sequence[str] | None, val_sequences: Sequence[str] | None, resume: bool,
                     init_ckpt: dict[str, Any] | None, epochs: int | None, progress: bool,
                     on_epoch, device: str | None, changes: Mapping[str, Any] | None = None,
                     sections: Sections, resolved_device: torch.device | None) -> TrainResult:
    if train_sequences is None:
        train_sequences = _split_sequences(stores, "train")
    # validation is never on the test drives by default: the tail of every training sequence (held in), unless
    # --val-sequences or a --val-store names other data
    held_in = val_sequences is None and val_stores == stores   # else: the named ones, or all of --val-store
    if val_sequences is None and not held_in and not resume:
        warn_validation_on_training(stores, val_stores, train_sequences)
    made: list[dict[str, Any]] = []
    if resume:
        from admbench.config import dump_config
        from admbench.train import resume_changes
        from admbench.train.trainer import _dist_info

        ckpt = load_checkpoint(run_dir)
        asked = {**(changes or {}), **({"train.epochs": int(epochs)} if epochs is not None else {})}
        cfg, made = resume_changes.apply_changes(ckpt["config"], asked, ckpt["epoch"])
        if made and _dist_info()[0] == 0:
            resume_changes.record_changes(run_dir, made)
            dump_config(cfg, run_dir / "config.yaml")   # config.yaml stays the config the run trains with
            for change in made:
                log.info("--resume: %s (recorded in %s)", resume_changes.describe(change), resume_changes.RECORD)
    if epochs is not None:   # the config the run records (config.yaml, checkpoints)
        cfg = {**cfg, "train": {**cfg["train"], "epochs": int(epochs)}}
    if device is not None:
        cfg = {**cfg, "train": {**cfg["train"], "device": str(device)}}
    if resume:   # the run's own config (with what the resume changed) is what trains, where it says
        sections = Sections.from_config(cfg)
        if device is None:
            resolved_device = resolve_device(sections.train.device)
    tcfg = sections.train
    split = (lambda part: HeldInSplit(part, tcfg.val_fraction)) if held_in else (lambda part: None)  # noqa: E731
    train_set = make_dataset(sections, stores, train_sequences, augment=True, held_in=split("train"))
    if held_in:
        val_set = make_dataset(sections, stores, train_sequences, augment=False, statistics=train_set.statistics(),
                               held_in=split("val"))
    else:
        val_set = (make_dataset(sections, val_stores, val_sequences, augment=False,
                                statistics=train_set.statistics()) if val_sequences != [] else None)
    from admbench.train.trainer import _dist_info

    if _dist_info()[0] == 0:
        write_validation_record(run_dir, val_set)
    torch.manual_seed(tcfg.seed)
    model, loss = model_from_config(sections)
    if not resume and init_ckpt is None:
        say_image_init(sections, model)
    window = tcfg.window
    fit_set = fit_subset(sections, stores, train_set)
    validate = None
    if val_set is not None and len(val_set.sequence_names):
        validate = lambda m, epoch: {**validation(m, val_set, window, figure=tcfg.logger != "none"),  # noqa: E731
                                     **fit_scores(m, fit_set, window)}
    elif fit_set is not None:
        validate = lambda m, epoch: fit_scores(m, fit_set, window)  # noqa: E731
    log.info("training on %d windows (%d sequences), validating on %d sequences", len(train_set),
             len(train_set.sequence_names), len(val_set.sequence_names) if val_set else 0)

    result = train(cfg, run_dir, model=model, loss_fn=loss, train_set=train_set, validate=validate, resume=resume,
                   init_from=init_ckpt, progress=progress, on_epoch=on_epoch,
                   run_folder=folder, sections=sections, device=resolved_device)
    result.resume_changes = made
    return result


def fit_subset(sections: Sections, stores: Sequence[Path], train_set: WindowDataset) -> WindowDataset | None:
    """The first training sequence, as trained on (its training part, not augmented): scored every epoch beside
    validation (`fit/...` in metrics.jsonl), so that a model that does not fit its own data shows."""
    if not train_set.sequence_names:
        return None
    si, name = train_set.sequence_names[0]
    return make_dataset(sections, [stores[si]], [name], augment=False, statistics=train_set.statistics(),
                        held_in=train_set.held_in)


def fit_scores(model: torch.nn.Module, data: WindowDataset | None, window: int) -> dict[str, Any]:
    """t_rel / r_rel / ATE of the training subset, keyed `fit/<metric>`."""
    from admbench.train.trainer import FIT_PREFIX

    if data is None:
        return {}
    return {f"{FIT_PREFIX}{k}": v for k, v in score(predict_all(model, data, window)).items()}


VALIDATION_RECORD = "validation.json"


def write_validation_record(run_dir: Path, val_set: WindowDataset | None) -> dict[str, Any]:
    """RUN/validation.json: what `best` was chosen on (the rule, each store's sequences and frame ranges), so
    that a prediction can refuse `best` on the frames it was selected with."""
    from admbench.atomic import write_text_atomic
    from admbench import json_io

    if val_set is None or not val_set.sequence_names:
        record: dict[str, Any] = {"rule": "none: no validation, `best` is not chosen", "sequences": []}
    else:
        rule = (val_set.held_in.describe() if val_set.held_in is not None
                else "the named validation sequences, whole")
        record = {"rule": rule, "sequences": [
            {"store": str(val_set.paths[si].resolve()), "dataset": val_set.store(si).attrs.get("dataset"),
             "sequence": name, "frames": list(val_set.frame_range(si, name))}
            for si, name in val_set.sequence_names]}
    Path(run_dir).mkdir(parents=True, exist_ok=True)
    write_text_atomic(Path(run_dir) / VALIDATION_RECORD, json_io.dumps(record, indent=2))
    return record


def validation_overlap(run_dir: Path, data: WindowDataset) -> list[str]:
    """Sequences of ``data`` (a prediction's) whose frames the run validated on: `best` was chosen on them."""
    import json

    path = Path(run_dir) / VALIDATION_RECORD
    if not path.is_file():
        return []
    seen = {(v.get("dataset"), v["sequence"]) for v in json.loads(path.read_text()).get("sequences", [])}
    return [name for si, name in data.sequence_names if (data.store(si).attrs.get("dataset"), name) in seen]


def validation_rule(run_dir: Path) -> str | None:
    """The run's validation rule (what `best` was chosen on), None for a run from before the record existed."""
    import json

    path = Path(run_dir) / VALIDATION_RECORD
    return json.loads(path.read_text()).get("rule") if path.is_file() else None


def validation(model: torch.nn.Module, data: WindowDataset, window: int, figure: bool) -> dict[str, Any]:
    """Validation metrics of every sequence, and the first sequence's trajectory plot for TensorBoard."""
    preds = predict_all(model, data, window)
    metrics: dict[str, Any] = score(preds)
    if figure and preds:
        from admbench.eval.plot_plane import plane_of_dataset

        first_store = data.sequence_names[0][0]
        plane = plane_of_dataset(data.store(first_store).attrs.get("dataset"))
        metrics["figure/trajectory"] = trajectory_image(preds[0], plane)
    return metrics


def check_input_shapes(ckpt: dict[str, Any], data: WindowDataset, store_names: str) -> None:
    """Refuse a store whose sensor inputs differ in shape from the ones the checkpoint was trained on."""
    trained = (ckpt.get("inputs") or {}).get("shapes") or {}
    here = data.input_shapes()
    bad = [f"{s}: trained on {tuple(trained[s])}, the store has {tuple(here[s])}"
           for s in here if s in trained and list(trained[s]) != list(here[s])]
    if bad:
        raise AdmbenchError(f"{store_names}: input shapes differ from the checkpoint {ckpt.get('path', '')} "
                            f"({'; '.join(bad)}); preprocess the store at the training resolution")


def load_model(checkpoint: Path) -> tuple[torch.nn.Module, dict[str, Any], dict[str, Any]]:
    """Model (on the CPU) with the checkpoint's weights and config; a config mismatch is a clear error."""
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

    ``out_dir`` is a prediction folder (`admbench.eval.prediction_folder`): its marker is written before any
    other file and its completion record `predict_summary.json` (checkpoint identity, stores, sequences,
    pose counts) after every other. A folder holding another prediction (or anything admbench did not
    write) is refused; ``overwrite`` deletes an earlier prediction folder there first. ``say`` gets a
    progress line per predicted sequence (default: the log).
    """
    from admbench.eval import prediction_folder as pf
    from admbench.eval.trajectory_io import prediction_file, write_kitti
    from admbench.train.degrade import for_prediction
    from admbench.train.prediction_folder import prediction_request, refuse_seed_set

    refuse_seed_set(checkpoint)
    run_dir = _run_of(Path(checkpoint))
    given = checkpoint
    checkpoint = resolve_checkpoint(checkpoint, which)
    model, cfg, ckpt = load_model(checkpoint)
    sections = Sections.from_config(cfg)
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
    for p in preds:
        write_kitti(prediction_file(out_dir / pf.TRAJECTORIES, p.name), p.poses)
        write_kitti(prediction_file(out_dir / pf.GROUND_TRUTH, p.name), p.gt)
        weights = (out_dir / "router_weights" / p.name).with_suffix(".parquet")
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
               "training_augment": (cfg.get("data") or {}).get("augment") or {}, "test_degradation": degradation,
               "request": request["identity"], "sha256": pf.content_digests(out_dir, [p.name for p in preds])}
    pf.write_record(out_dir, summary)   # last: the folder is complete from here on
    return preds


def _run_of(path: Path) -> Path | None:
    """The run folder a checkpoint argument belongs to (the folder, its checkpoints/, or a file in there)."""
    for folder in (path, path.parent, path.parent.parent):
        if (folder / "checkpoints").is_dir():
            return folder
    return None


def say_image_init(sections: Sections | dict, model: Any) -> None:
    """Say, once, that a camera model trained from scratch starts from random image weights (no weights are
    downloaded). Only training from scratch says it: predict, resume and --init-from load theirs.
    ``sections``: the parsed sections, or a config mapping (parsed here)."""
    sections = Sections.from_config(sections)
    if "rgb" in getattr(model, "sensors", ()) and not sections.model.resnet_weights:
        log.info("image encoder: ResNet-%s randomly initialised (no weight file given; pretrained ImageNet "
                 "weights are not downloaded)", sections.model.resnet_depth)
