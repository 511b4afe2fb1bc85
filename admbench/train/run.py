"""From a config and stores to a trained run folder.

This is the glue the CLI and the demo share: the training and validation datasets from the config's
`train:` and `data:` sections (`admbench.windows.from_config.make_dataset`), and the validation callback
(whole-sequence prediction, `admbench.predict`, scored by the eval stage).
"""

from __future__ import annotations

import dataclasses
import json
import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch

from admbench.checkpoints.files import load_checkpoint
from admbench.config.sections import Sections
from admbench.device import resolve_device
from admbench.errors import AdmbenchError
from admbench.models.build import model_from_config
from admbench.predict.stitch import SequencePrediction, predict_all
from admbench.predict.trajectory_plot import trajectory_image
from admbench.predict.validation_record import write_validation_record
from admbench.store.splits import split_sequences as _split_sequences
from admbench.train.request import TrainingRequest
from admbench.train.trainer import TrainJob, TrainResult, train
from admbench.windows.dataset import HeldInSplit, WindowDataset
from admbench.windows.from_config import make_dataset

log = logging.getLogger(__name__)

#: What a new run was started on (stores, sequences, --init-from), in its folder: the same command line given
#: again continues the run it started (`same_unfinished_run`).
STARTED = "started_with.json"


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




def score(preds: list[SequencePrediction]) -> dict[str, float]:
    """Validation metrics through the eval stage: every registered metric (pooled drift; mean of per-sequence
    ATE / RPE, a NaN kept so that a diverged model shows) and the drift segment count."""
    from admbench.eval.evaluate import evaluate
    from admbench.eval.metrics import validation_summary

    return validation_summary(evaluate({p.name: p.poses for p in preds}, {p.name: p.gt for p in preds}))


def run_training(sections: Sections, request: TrainingRequest) -> TrainResult:
    """Train per ``sections`` as ``request`` says: on ``request.stores`` into ``request.run_dir``, validating each
    epoch on ``request.val_stores`` (default: held in, the tail of every training sequence).

    The request's ``epochs`` / ``device`` override ``train.epochs`` / ``train.device`` (checked as the section
    checks a config value, also on resume); its ``resolved_device`` is used where given, else the device is
    resolved here, once. A resume without ``device`` trains where its own checkpointed config says.

    With ``resume`` the run's own checkpointed config is used (``sections`` is only checked): ``device`` may move
    it, and ``changes`` (dotted key -> value, what the user named; ``epochs`` counts as ``train.epochs``) may
    change its lr, epochs and lr schedule from the next epoch on, recorded in `RUN/resume_changes.json`
    (`admbench.train.resume_changes`); a named change of any other key is refused. The model is built after
    seeding, so two runs of one config start from the same weights. ``config_name`` is written into a new run's
    marker, for `admbench runs`.

    ``run_dir`` gets the ownership marker of a run and is locked for the whole run (`RunFolder`): an existing
    non-empty folder needs ``resume`` (continue it) or ``overwrite`` (clear it first; refused for a folder that
    is not an admbench run or that holds one of the stores or ``init_from``). Neither passed, a folder holding an
    unfinished run that the same request started (same config, stores and sequences; one stopped by Ctrl-C) is
    resumed (`same_unfinished_run`); a finished run or another config still needs ``resume`` or ``overwrite``.
    """
    from admbench.train.run_folder import RunFolder, on_rank0
    from admbench.train.trainer import _dist_info, load_init_checkpoint

    stores = [Path(s) for s in request.stores]
    val_stores = [Path(s) for s in request.val_stores] or stores
    # a typo (or --epochs out of range) is an error even on resume
    sections = sections.with_values(request.overrides())
    device = request.resolved_device
    if device is None and (request.device is not None or not request.resume):
        device = resolve_device(sections.train.device)
    request = dataclasses.replace(request, stores=stores, val_stores=val_stores, resolved_device=device)
    if not request.resume and not request.overwrite and same_unfinished_run(request, sections):
        log.info("%s: the run this command started is unfinished: resuming it (--overwrite starts it anew)",
                 request.run_dir)
        request = dataclasses.replace(request, resume=True, changes=None)
    init_ckpt = None
    if request.init_from is not None and not request.resume:
        init_ckpt = load_init_checkpoint(request.init_from, sections)
    rank, world = _dist_info()
    for store in [*request.stores, *request.val_stores]:   # a run inside a store would be written into its input
        if Path(store).resolve() in Path(request.run_dir).resolve().parents:
            raise AdmbenchError(f"{request.run_dir}: lies inside the store {store}; choose an --out outside it")
    folder = RunFolder(request.run_dir, resume=request.resume, overwrite=request.overwrite, enabled=rank == 0,
                       inputs=[*stores, *val_stores, request.init_from, init_ckpt["path"] if init_ckpt else None],
                       marker_info={"config": request.config_name} if request.config_name else None)
    on_rank0(folder.prepare, rank, world)
    try:
        return _run_training_in(folder, sections, request, init_ckpt)
    except BaseException:   # a start that fails (or is interrupted) before its first checkpoint leaves nothing
        folder.abandon_unstarted()
        raise
    finally:
        folder.release()


def _run_training_in(folder, sections: Sections, request: TrainingRequest,
                     init_ckpt: dict[str, Any] | None) -> TrainResult:
    from admbench.train.trainer import _dist_info

    run_dir, stores, val_stores = Path(request.run_dir), list(request.stores), list(request.val_stores)
    train_sequences, val_sequences = request.train_sequences, request.val_sequences
    if train_sequences is None:
        train_sequences = _split_sequences(stores, "train")
    # validation is never on the test drives by default: the tail of every training sequence (held in), unless
    # --val-sequences or a --val-store names other data
    held_in = val_sequences is None and val_stores == stores   # else: the named ones, or all of --val-store
    if val_sequences is None and not held_in and not request.resume:
        warn_validation_on_training(stores, val_stores, train_sequences)
    made: list[dict[str, Any]] = []
    device = request.resolved_device
    if request.resume:   # the run's own config (with what the resume changed) is what trains, where it says
        sections, made = _resumed_sections(run_dir, request)
        if request.device is None:
            device = resolve_device(sections.train.device)
    tcfg = sections.train
    split = (lambda part: HeldInSplit(part, tcfg.val_fraction)) if held_in else (lambda part: None)  # noqa: E731
    train_set = make_dataset(sections, stores, train_sequences, augment=True, held_in=split("train"))
    if held_in:
        val_set = make_dataset(sections, stores, train_sequences, augment=False, statistics=train_set.statistics(),
                               held_in=split("val"))
    else:
        val_set = (make_dataset(sections, val_stores, val_sequences, augment=False,
                                statistics=train_set.statistics()) if val_sequences != [] else None)
    if _dist_info()[0] == 0:
        write_validation_record(run_dir, val_set)
        if not request.resume:
            from admbench.atomic import write_text_atomic

            write_text_atomic(run_dir / STARTED, json.dumps(started_with(request), indent=2) + "\n")
    torch.manual_seed(tcfg.seed)
    model, loss = model_from_config(sections)
    if not request.resume and init_ckpt is None:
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

    result = train(sections, TrainJob(run_dir=run_dir, model=model, loss_fn=loss, train_set=train_set,
                                      validate=validate, resume=request.resume, init_from=init_ckpt,
                                      progress=request.progress, on_epoch=request.on_epoch, run_folder=folder,
                                      device=device))
    result.resume_changes = made
    return result


def started_with(request: TrainingRequest) -> dict[str, Any]:
    """What a run is started on besides its config: the stores (resolved), the sequences and --init-from."""
    def paths(items):
        return [str(Path(p).resolve()) for p in items]

    return {"stores": paths(request.stores), "val_stores": paths(request.val_stores),
            "train_sequences": None if request.train_sequences is None else list(request.train_sequences),
            "val_sequences": None if request.val_sequences is None else list(request.val_sequences),
            "init_from": None if request.init_from is None else str(Path(request.init_from).resolve())}


def same_unfinished_run(request: TrainingRequest, sections: Sections) -> bool:
    """Whether ``request.run_dir`` holds an unfinished run (a mid-epoch checkpoint, or fewer epochs than its config
    asks) that was started with this config (``sections`` with the request's --epochs / --device) on these stores
    and sequences: the same command line given again after Ctrl-C. A run without the record of its start
    (`STARTED`, written by older versions) is never taken for one."""
    from admbench.ownership import read_marker
    from admbench.train.run_folder import RUN, has_checkpoint

    run_dir = Path(request.run_dir)
    try:
        marker = read_marker(run_dir)
        if not (marker and marker.get("admbench_output") == RUN and has_checkpoint(run_dir)
                and (run_dir / STARTED).is_file()):
            return False
        if json.loads((run_dir / STARTED).read_text(encoding="utf-8")) != started_with(request):
            return False
    except (OSError, ValueError, AdmbenchError):
        return False   # not readable as a run: the folder's own checks say why
    try:
        ckpt = load_checkpoint(run_dir)
        used = Sections.from_config(ckpt["config"])
    except AdmbenchError:
        return False   # a damaged checkpoint: --resume says so, in its words
    finished = not (ckpt.get("extra") or {}).get("mid_epoch") and int(ckpt["epoch"]) >= int(used.train.epochs)
    given = Sections.from_config(sections.with_values(request.overrides()).to_dict())   # typed as `used` is
    return not finished and used.to_dict() == given.to_dict()


def _resumed_sections(run_dir: Path, request: TrainingRequest) -> tuple[Sections, list[dict[str, Any]]]:
    """The run's checkpointed config with what the resume may change (recorded, and config.yaml rewritten when
    it changed), parsed once, with the request's ``--epochs`` / ``--device``; and the changes made."""
    from admbench.config import dump_config
    from admbench.train import resume_changes
    from admbench.train.trainer import _dist_info

    ckpt = load_checkpoint(run_dir)
    asked = {**(request.changes or {}), **({"train.epochs": int(request.epochs)} if request.epochs is not None else {})}
    cfg, made = resume_changes.apply_changes(ckpt["config"], asked, ckpt["epoch"])
    if made and _dist_info()[0] == 0:
        resume_changes.record_changes(run_dir, made)
        dump_config(cfg, run_dir / "config.yaml")   # config.yaml stays the config the run trains with
        for change in made:
            log.info("--resume: %s (recorded in %s)", resume_changes.describe(change), resume_changes.RECORD)
    return Sections.from_config(cfg).with_values(request.overrides()), made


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


def say_image_init(sections: Sections, model: Any) -> None:
    """Say, once, that a camera model trained from scratch starts from random image weights (no weights are
    downloaded). Only training from scratch says it: predict, resume and --init-from load theirs."""
    if "rgb" in getattr(model, "sensors", ()) and not sections.model.resnet_weights:
        log.info("image encoder: ResNet-%s randomly initialised (no weight file given; pretrained ImageNet "
                 "weights are not downloaded)", sections.model.resnet_depth)
