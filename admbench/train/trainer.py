"""The training loop: AdamW or SGD, lr schedule, mixed precision, per-epoch validation, exact resume, DDP.

Determinism is what makes resume exact: the sample order of epoch e is a pure function of
(seed, e) (a `DistributedSampler`, also with one process), RNG states are checkpointed, and a
resumed run starts at the next epoch boundary with the same weights, optimiser and RNG state, or, from a
mid-epoch checkpoint (`train.checkpoint_every`, Ctrl-C), at the next batch of the same epoch (`mid_epoch`).
The same sampler makes a 2-process DDP run see the same global batches as one process.
The scheduler and gradient scaler are checkpointed too; `best` and pruning are in `keeping`.
"""

from __future__ import annotations

import json
import logging
import math
import os
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
import torch.distributed as dist
from torch.utils.data import DataLoader, Dataset, DistributedSampler

from admbench import json_io
from admbench.atomic import write_text_atomic
from admbench.checkpoints.files import load_checkpoint, save_checkpoint, set_rng_state
from admbench.checkpoints.keeping import BestTracker, prune_checkpoints
from admbench.config import dump_config
from admbench.config.data import DataConfig
from admbench.config.fields import default_of
from admbench.config.sections import Sections
from admbench.config.train import checkpoint_interval
from admbench.device import resolve_device, to_model_batch
from admbench.errors import AdmbenchError, ConfigError
from admbench.train.config import TrainConfig
from admbench.train.mid_epoch import (
    MID_EPOCH,
    CheckpointClock,
    Interrupts,
    LoaderStopped,
    ResumableSampler,
    batches_of,
    check_position,
    describe,
    restore_tally,
    tally_state,
)
from admbench.train.precision import autocast, grad_scaler, outputs_fp32
from admbench.train.run_folder import RunFolder, on_rank0
from admbench.train.schedule import lr_factor, make_scheduler
from admbench.train.step_tally import StepTally
from admbench.train.tensorboard_log import RunLogger
from admbench.windows.dataset import EpochIndexSampler

log = logging.getLogger(__name__)
_EXPERT = re.compile(r"\.experts\.(\d+)\.")
#: Training steps between host reads of the loss (progress bar, finiteness check); see `step_tally`.
LOG_EVERY = 20


@dataclass
class TrainResult:
    run_dir: Path
    epochs: int
    last_checkpoint: Path
    history: list[dict[str, Any]]
    best_checkpoint: Path | None = None
    resume_changes: list[dict[str, Any]] = field(default_factory=list)  #: what a resume changed (resume_changes)


#: Metrics of the training subset (how well the model fits what it trains on) carry this prefix in metrics.jsonl.
FIT_PREFIX = "fit/"


def _dist_info() -> tuple[int, int]:
    if dist.is_available() and dist.is_initialized():
        return dist.get_rank(), dist.get_world_size()
    return 0, 1


def _model_section(cfg: dict[str, Any] | None):
    """The typed model section of a checkpoint's recorded config (its defaults where it records none)."""
    from admbench.models.config import ModelConfig

    return ModelConfig.from_dict((cfg or {}).get("model") or {})


def remap_sensors(state: dict[str, torch.Tensor], src: list[str], dst: list[str]) -> dict[str, torch.Tensor]:
    """Re-index per-sensor weights (ASMoE experts, missing-step tokens) from ``src``'s sensor order to ``dst``'s.

    Experts are numbered by sensor position, so RLVIO's expert 0 (radar) must not become LVIO's
    expert 0 (lidar); sensors the target lacks are dropped, new ones keep their fresh init.
    """
    pos = {name: i for i, name in enumerate(src)}
    out = {}
    for key, value in state.items():
        match = _EXPERT.search(key)
        if match:
            sensor = src[int(match.group(1))] if int(match.group(1)) < len(src) else None
            if sensor in dst:
                out[_EXPERT.sub(f".experts.{dst.index(sensor)}.", key, count=1)] = value
            continue
        if key == "missing" and value.shape[0] == len(src):
            keep = [s for s in dst if s in pos]
            if len(keep) == len(dst):
                out[key] = value[[pos[s] for s in dst]]
            continue
        out[key] = value
    return out


def _motion_frame(cfg: dict[str, Any] | None) -> str:
    """A checkpoint's recorded `data.motion_frame` (the default where it records none)."""
    return str(((cfg or {}).get("data") or {}).get("motion_frame", default_of(DataConfig, "motion_frame")))


def _prior(cfg: dict[str, Any] | None, key: str) -> str:
    """A checkpoint's recorded `model.imu_prior` or `model.lidar_prior` (none where it records none)."""
    return str(((cfg or {}).get("model") or {}).get(key, "none"))


def _too_few_windows(train_set, batch: int) -> str:
    """Why there is not one batch: the windows there are, the frames each sequence has, what a window needs."""
    frames = ", ".join(f"{name} {hi - lo}" for (si, name) in train_set.sequence_names
                       for lo, hi in [train_set.frame_range(si, name)])
    return (f"training set of {len(train_set)} windows is smaller than one batch of {batch}: a window needs "
            f"{train_set.window + 1} frames (train.window {train_set.window}, one every train.stride = "
            f"{train_set.stride} frames); the training frames per sequence are: {frames or 'none'}")


def check_init_compatible(sections: Sections, ckpt: dict[str, Any]) -> None:
    """Refuse a fine-tuning whose outputs would change meaning: another `data.motion_frame`, `model.imu_prior` or
    `model.lidar_prior`."""
    old, new = _motion_frame(ckpt.get("config")), str(sections.data.motion_frame)
    if old != new:
        raise ConfigError(f"--init-from {ckpt.get('path', '')}: the checkpoint was trained with data.motion_frame "
                          f"{old!r}, this config has {new!r}; its heads predict motion in other axes, so fine-tune "
                          f"with --set data.motion_frame={old} or train from scratch")
    old, new = _prior(ckpt.get("config"), "imu_prior"), str(sections.model.imu_prior)
    if old != new:
        raise ConfigError(f"--init-from {ckpt.get('path', '')}: the checkpoint was trained with model.imu_prior "
                          f"{old!r}, this config has {new!r}; its rotation head predicts "
                          f"{'a correction to the gyro' if old == 'gyro' else 'the whole rotation'}, so fine-tune "
                          f"with --set model.imu_prior={old} or train from scratch")
    old, new = _prior(ckpt.get("config"), "lidar_prior"), str(sections.model.lidar_prior)
    if old != new:
        raise ConfigError(f"--init-from {ckpt.get('path', '')}: the checkpoint was trained with model.lidar_prior "
                          f"{old!r}, this config has {new!r}; its translation head predicts "
                          f"{'a correction to the scans' if old == 'scan' else 'the whole translation'}, so "
                          f"fine-tune with --set model.lidar_prior={old} or train from scratch")


#: The heads' output layers (`Head.net[-1][-1]`), whose outputs are multiplied by the unit of the branch.
_HEAD_OUTPUTS = {"translation": "head_translation.net.1.2.", "rotation": "head_rotation.net.1.2."}


def convert_head_units(state: dict[str, torch.Tensor], old: dict[str, float],
                       new: dict[str, float]) -> dict[str, dict[str, float]]:
    """Rescale the heads' last linear layer in ``state`` so it predicts the same motion in the ``new`` units.

    A head predicts motion / unit (the model multiplies its output by the unit), so weight and bias scaled by
    old_unit / new_unit give the same physical motion for the same input (up to float rounding).
    Returns what was converted: {branch: {from, to, scale}}.
    """
    done = {}
    for branch, prefix in _HEAD_OUTPUTS.items():
        if old[branch] == new[branch]:
            continue
        scale = old[branch] / new[branch]
        for name in (prefix + "weight", prefix + "bias"):
            if name in state:
                state[name] = (state[name].double() * scale).to(state[name].dtype)
        done[branch] = {"from": old[branch], "to": new[branch], "scale": scale}
    return done


def load_init_checkpoint(init_from: Path, sections: Sections) -> dict[str, Any]:
    """The checkpoint (file or run folder) a new run initialises from, checked against the run's ``sections``
    (`check_init_compatible`); its ``source`` is ``init_from`` as given (named so in init_from.json)."""
    ckpt = load_checkpoint(init_from)
    ckpt["source"] = str(init_from)
    check_init_compatible(sections, ckpt)
    return ckpt


def init_from_checkpoint(model: torch.nn.Module, path: Path | dict[str, Any],
                         sections: Sections | None = None) -> dict[str, list[str]]:
    """Load every parameter whose name and shape match (fine-tuning across datasets / sensor sets).

    Per-sensor weights are matched by sensor name, not position (see `remap_sensors`). ``path`` is a
    checkpoint (file or run folder) or one already loaded by `load_checkpoint`. Heads trained in other
    units (`model.rotation_unit`, `model.translation_unit`) are converted to the model's own units
    (`convert_head_units`); ``sections`` (the new run's config) is checked with `check_init_compatible`.
    """
    ckpt = path if isinstance(path, dict) else load_checkpoint(path)
    if sections is not None:
        check_init_compatible(sections, ckpt)
    state = dict(ckpt["model"])
    model_cfg = getattr(model, "config", None)
    recorded = _model_section(ckpt["config"])
    if model_cfg is not None and hasattr(model_cfg, "rotation_unit"):
        target = {"translation": float(model_cfg.translation_unit), "rotation": float(model_cfg.rotation_unit)}
        source = {"translation": recorded.translation_unit, "rotation": recorded.rotation_unit}
        converted = convert_head_units(state, source, target)
    else:
        converted = {}
    src = list(recorded.sensors) if (ckpt["config"] or {}).get("model") else None   # no record: no remap
    dst = list(getattr(model, "sensors", []) or [])
    if src and dst and src != dst:
        state = remap_sensors(state, src, dst)
    own = model.state_dict()
    loaded, shape_mismatch = [], []
    for name, value in state.items():
        if name in own and own[name].shape == value.shape:
            own[name] = value
            loaded.append(name)
        elif name in own:
            shape_mismatch.append(name)
    model.load_state_dict(own)
    not_in_ckpt = [n for n in own if n not in state]
    unused = [n for n in ckpt["model"] if n not in own and not _EXPERT.search(n)]
    return {"source_sensors": src, "target_sensors": dst, "loaded": loaded, "shape_mismatch": shape_mismatch,
            "not_in_checkpoint": not_in_ckpt, "unused_from_checkpoint": unused, "units_converted": converted}


def make_optimizer(params: list[torch.nn.Parameter], tcfg: TrainConfig) -> torch.optim.Optimizer:
    """`train.optimizer`: AdamW (the paper's) or SGD with momentum."""
    if tcfg.optimizer == "sgd":
        return torch.optim.SGD(params, lr=tcfg.lr, momentum=tcfg.momentum, weight_decay=tcfg.weight_decay)
    return torch.optim.AdamW(params, lr=tcfg.lr, weight_decay=tcfg.weight_decay)


def make_loader(train_set: Dataset, sampler: EpochIndexSampler, batch: int, tcfg: TrainConfig,
                device: torch.device) -> DataLoader:
    """Pinned memory on CUDA (asynchronous copies), persistent workers with prefetch when workers are used."""
    workers = tcfg.num_workers
    extra = {"persistent_workers": True, "prefetch_factor": tcfg.prefetch_factor} if workers else {}
    return DataLoader(train_set, batch_size=batch, sampler=sampler, drop_last=True, num_workers=workers,
                      pin_memory=device.type == "cuda", **extra)


@dataclass
class TrainJob:
    """What `train` trains and into which run folder (the config is `train`'s ``sections``).

    ``validate(model, epoch)`` returns metrics; entries under ``figure/`` are (H, W, 3) images for TensorBoard.
    ``init_from``: a checkpoint (file or run folder) to initialise a new run from, or one already loaded and
    checked by `load_init_checkpoint`. ``run_folder``: the `RunFolder` the caller already holds (else prepared
    by `train`: marker, writer lock held until the end; an existing non-empty folder needs ``resume`` or
    ``overwrite``, which refuses a folder holding one of ``inputs`` or ``init_from``). ``device``: where
    ``train.device`` was resolved by the caller (else resolved by `train`).
    """

    run_dir: Path
    model: torch.nn.Module
    loss_fn: torch.nn.Module
    train_set: Dataset
    validate: Callable[[torch.nn.Module, int], dict[str, Any]] | None = None
    resume: bool = False
    init_from: Path | dict[str, Any] | None = None
    progress: bool = True
    on_epoch: Callable[[dict[str, Any]], None] | None = None
    overwrite: bool = False
    inputs: Sequence[Path] = ()
    run_folder: RunFolder | None = None
    device: torch.device | None = None


def train(sections: Sections, job: TrainJob) -> TrainResult:
    """Train ``job.model`` per ``sections`` into ``job.run_dir`` (config, metrics.jsonl, checkpoints/, latest,
    best), for ``train.epochs`` epochs."""
    tcfg = sections.train
    rank, world = _dist_info()
    device = job.device
    if device is None:
        device = resolve_device(tcfg.device)  # a device that is not there is refused before the folder is touched
    run_dir = Path(job.run_dir)
    init_ckpt = None
    if job.init_from is not None and not job.resume:
        init_ckpt = (job.init_from if isinstance(job.init_from, dict)
                     else load_init_checkpoint(job.init_from, sections))
    folder = job.run_folder
    if folder is None:
        source = init_ckpt.get("path") if init_ckpt is not None else None
        folder = RunFolder(run_dir, resume=job.resume, overwrite=job.overwrite,
                           inputs=[*job.inputs, source, None if isinstance(job.init_from, dict) else job.init_from],
                           enabled=rank == 0)
        on_rank0(folder.prepare, rank, world)
    try:
        return _train_in_folder(sections, job, run_dir, rank, world, device, init_ckpt)
    finally:
        if job.run_folder is None:
            folder.release()


def _train_in_folder(sections: Sections, job: TrainJob, run_dir: Path, rank: int, world: int,
                     device: torch.device, init_ckpt: dict[str, Any] | None) -> TrainResult:
    tcfg, cfg = sections.train, sections.to_dict()   # cfg: what config.yaml and every checkpoint record
    model, loss_fn, train_set, validate = job.model, job.loss_fn, job.train_set, job.validate
    progress, on_epoch, resume = job.progress, job.on_epoch, job.resume
    ckpt_dir = run_dir / "checkpoints"
    epochs = int(tcfg.epochs)
    global_batch = tcfg.batch_size
    if global_batch % world:
        raise AdmbenchError(f"batch_size {global_batch} is not divisible by the {world} processes")
    seed = tcfg.seed

    model.to(device)
    loss_fn.to(device)
    params = list(model.parameters()) + [p for p in loss_fn.parameters() if p.requires_grad]
    optimizer = make_optimizer(params, tcfg)
    scaler = grad_scaler(device, tcfg.precision)
    sampler = ResumableSampler(DistributedSampler(train_set, num_replicas=world, rank=rank, shuffle=True,
                                                  seed=seed, drop_last=True))
    loader = make_loader(train_set, sampler, global_batch // world, tcfg, device)
    if len(loader) == 0:
        raise AdmbenchError(_too_few_windows(train_set, global_batch))
    scheduler = make_scheduler(optimizer, tcfg, len(loader))

    start_epoch, step, history, position, resumed_rng = 0, 0, [], None, None
    if resume:
        ckpt = load_checkpoint(run_dir)
        model.load_state_dict(ckpt["model"])
        loss_fn.load_state_dict(ckpt["extra"]["loss"])
        optimizer.load_state_dict(ckpt["optimizer"])
        if "scheduler" in ckpt["extra"]:
            scheduler.load_state_dict(ckpt["extra"]["scheduler"])
        _follow_config_lr(optimizer, scheduler, tcfg, len(loader))
        if ckpt["extra"].get("scaler"):
            scaler.load_state_dict(ckpt["extra"]["scaler"])
        set_rng_state(ckpt["rng"])
        start_epoch, step = ckpt["epoch"], ckpt["step"]
        position, resumed_rng = check_position(ckpt, len(loader), world), ckpt["rng"]
        history = (_read_history(run_dir / "metrics.jsonl", start_epoch, ckpt["extra"].get("record"))
                   if rank == 0 else [])
        if rank == 0 and position is not None:
            log.info("resumed %s part way through epoch %d (%d of %d steps done, step %d)", ckpt["path"],
                     start_epoch + 1, position["batches"], len(loader), step)
        elif rank == 0:
            log.info("resumed %s at epoch %d (step %d)", ckpt["path"], start_epoch, step)
    else:
        torch.manual_seed(seed)
        if init_ckpt is not None:
            init_from = str(init_ckpt.get("source", init_ckpt["path"]))
            report = init_from_checkpoint(model, init_ckpt)
            if rank == 0:
                _write_json(run_dir / "init_from.json", {"checkpoint": init_from, **report})
                # A successful initialisation is news, not a warning; a tensor that could not be used is.
                unfit = report["shape_mismatch"] or report["not_in_checkpoint"]
                (log.warning if unfit else log.info)(
                    "init from %s: %d tensors loaded, %d shape mismatch, %d not in checkpoint, %d of the checkpoint "
                    "unused (sensors or parts this model does not have)", init_from, len(report["loaded"]),
                    len(report["shape_mismatch"]), len(report["not_in_checkpoint"]),
                    len(report["unused_from_checkpoint"]))
                for branch, conv in report["units_converted"].items():
                    log.warning("init from %s: %s head converted from unit %g to %g (output layer x %g)",
                                init_from, branch, conv["from"], conv["to"], conv["scale"])
        if rank == 0:
            run_dir.mkdir(parents=True, exist_ok=True)
            dump_config(cfg, run_dir / "config.yaml")
            write_text_atomic(run_dir / "metrics.jsonl", "")

    train_model = model
    if dist.is_available() and dist.is_initialized():  # also a 1-process torchrun: the same DDP code path
        train_model = torch.nn.parallel.DistributedDataParallel(
            model, device_ids=[device.index] if device.type == "cuda" else None)
    if tcfg.compile:
        train_model = torch.compile(train_model)
    inputs_meta = _input_meta(model, train_set)
    best = BestTracker(ckpt_dir, tcfg.best_metric)
    logger = RunLogger(run_dir, enabled=rank == 0 and tcfg.logger == "tensorboard", resume_epoch=start_epoch)

    last_ckpt = ckpt_dir / f"epoch_{start_epoch:04d}.pt"
    clock = CheckpointClock(checkpoint_interval(tcfg.checkpoint_every))
    steps = len(loader)

    def save_mid_epoch(epoch: int, done: int, seen: int, t0: float, tally: StepTally, bar: _progress) -> Path:
        """Checkpoint after the ``done``-th step of ``epoch`` (every process takes part; rank 0 writes)."""
        _read_or_stop(tally, epoch, last_ckpt, bar)   # a non-finite loss is never checkpointed
        ranks = [tally_state(tally)]
        if world > 1:
            ranks = [None] * world
            dist.all_gather_object(ranks, tally_state(tally))
        path = ckpt_dir / MID_EPOCH
        if rank == 0:
            extra = {"loss": loss_fn.state_dict(), "scheduler": scheduler.state_dict(), "scaler": scaler.state_dict(),
                     "mid_epoch": {"batches": done, "steps_per_epoch": steps, "seen": seen,
                                   "seconds": time.perf_counter() - t0, "ranks": ranks}}
            if history:   # the row of the last whole epoch, as its own checkpoint holds it
                extra["record"] = json_io.dumps(history[-1])
            save_checkpoint(path, model=model, optimizer=optimizer, epoch=epoch, step=step, config=cfg,
                            inputs=inputs_meta, extra=extra)
        clock.reset()
        return path

    try:
        with Interrupts(enabled=world == 1) as interrupts:
            for epoch in range(start_epoch, epochs):
                if interrupts.requested:   # noted during the last epoch's validation or checkpoint: it is saved
                    _stop(last_ckpt)
                sampler.set_epoch(epoch)
                if hasattr(train_set, "set_epoch"):
                    train_set.set_epoch(epoch)
                model.train()
                t0, seen, done = time.perf_counter(), 0, 0
                tally = StepTally(LOG_EVERY, list(getattr(model, "sensors", [])))
                if position is not None:   # a mid-epoch checkpoint: this epoch from its next batch on
                    done, seen = int(position["batches"]), int(position["seen"])
                    t0 -= float(position["seconds"])
                    sampler.start = done * loader.batch_size
                    restore_tally(tally, position["ranks"][rank], device)
                bar = _progress(steps, f"epoch {epoch + 1}/{epochs}", enabled=progress and rank == 0, done=done)
                batches = iter(loader)
                if position is not None:   # making the iterator drew from torch's RNG; the saved state holds that
                    set_rng_state(resumed_rng)
                    position = None

                try:
                    for batch in batches_of(batches, interrupts):
                        inputs, target = to_model_batch(batch, device)
                        with autocast(device, tcfg.precision):
                            out = train_model(inputs)
                        out = outputs_fp32(out)
                        losses = loss_fn(out, target)
                        loss = losses["total"]
                        optimizer.zero_grad(set_to_none=True)
                        scaler.scale(loss).backward()
                        if world > 1:
                            _average_loss_grads(loss_fn, world)
                        if tcfg.grad_clip:
                            scaler.unscale_(optimizer)
                            torch.nn.utils.clip_grad_norm_(params, float(tcfg.grad_clip))
                        scaler.step(optimizer)
                        scaler.update()
                        scheduler.step()
                        tally.add(step, losses, out)
                        step += 1
                        done += 1
                        seen += target.shape[0] * world
                        shown = _read_or_stop(tally, epoch, last_ckpt, bar) if tally.due() else None
                        bar.update(loss=shown, rate=seen / max(time.perf_counter() - t0, 1e-9))
                        if done < steps and (interrupts.requested or _mid_epoch_due(clock, step, world)):
                            last_ckpt = save_mid_epoch(epoch, done, seen, t0, tally, bar)
                            if interrupts.requested:
                                bar.close()
                                _stop(describe(last_ckpt, epoch, done, steps))
                except LoaderStopped:   # its workers got the Ctrl-C too; the last step is complete
                    last_ckpt = save_mid_epoch(epoch, done, seen, t0, tally, bar)
                    bar.close()
                    _stop(describe(last_ckpt, epoch, done, steps))
                _read_or_stop(tally, epoch, last_ckpt, bar)  # before anything of this epoch is validated or saved
                bar.close()
                n = steps
                terms_mean, router_mean = tally.means(n)
                losses_mean = {k: _all_reduce_mean(v) for k, v in terms_mean.items()}
                record = {"epoch": epoch + 1, "step": step, "loss": losses_mean["total"],
                          **{f"loss/{k}": v for k, v in losses_mean.items() if k != "total"},
                          "samples_per_s": seen / (time.perf_counter() - t0), "lr": optimizer.param_groups[0]["lr"],
                          **router_mean}
                images = {}
                if validate is not None and rank == 0:
                    model.eval()
                    with torch.no_grad():
                        for k, v in validate(model, epoch + 1).items():
                            if k.startswith("figure/"):
                                images[f"val/{k[len('figure/'):]}"] = v
                            elif k.startswith(FIT_PREFIX):   # the training subset's scores, beside validation's
                                record[k] = v
                            else:
                                record[f"val/{k}"] = v
                record["epoch_seconds"] = time.perf_counter() - t0   # training and validation (`admbench runs`)
                record["device"] = str(device)
                history.append(record)
                if rank == 0:
                    last_ckpt = save_checkpoint(
                        ckpt_dir / f"epoch_{epoch + 1:04d}.pt", model=model, optimizer=optimizer, epoch=epoch + 1,
                        step=step, config=cfg, inputs=inputs_meta,
                        extra={"loss": loss_fn.state_dict(), "record": json_io.dumps(record),
                               "scheduler": scheduler.state_dict(), "scaler": scaler.state_dict()})
                    (ckpt_dir / MID_EPOCH).unlink(missing_ok=True)   # `latest` names the epoch's own now
                    best.update(record, last_ckpt)
                    prune_checkpoints(ckpt_dir, tcfg.keep_last, {last_ckpt.name, best.checkpoint or ""})
                    _append_record(run_dir / "metrics.jsonl", record)
                    logger.epoch(record, images)
                    if on_epoch is not None:
                        on_epoch(record)
                else:
                    last_ckpt = ckpt_dir / f"epoch_{epoch + 1:04d}.pt"
                clock.reset()
                if world > 1:
                    dist.barrier()
    finally:
        logger.close()
    best_path = ckpt_dir / best.checkpoint if best.checkpoint else None
    return TrainResult(run_dir=run_dir, epochs=epochs, last_checkpoint=last_ckpt, history=history,
                       best_checkpoint=best_path)


def _mid_epoch_due(clock: CheckpointClock, step: int, world: int) -> bool:
    """Whether `train.checkpoint_every` asks for a checkpoint after ``step``; under DDP a time is read by rank 0,
    every `LOG_EVERY` steps, and shared, so that every process checkpoints after the same step."""
    if clock.kind != "seconds" or world == 1:
        return clock.due(step)
    if step % LOG_EVERY:
        return False
    flag = [clock.due(step)]
    dist.broadcast_object_list(flag, src=0)
    return bool(flag[0])


def _stop(saved: Path | str) -> None:
    """End a run that Ctrl-C stopped, once ``saved`` (the checkpoint it resumes from) is on disk."""
    log.warning("interrupted: saved %s; the same command resumes the run (as does --resume)", saved)
    raise KeyboardInterrupt


def _follow_config_lr(optimizer: torch.optim.Optimizer, scheduler: torch.optim.lr_scheduler.LambdaLR,
                      tcfg: TrainConfig, steps_per_epoch: int) -> None:
    """After a resume, go on with the config's lr and schedule where they changed (`--resume --set train.lr=..`).

    The restored optimiser and scheduler carry the base lr they were made with; the next step's lr becomes
    ``train.lr`` times the schedule's factor at the step count reached. Unchanged settings are left as restored.
    """
    lr = tcfg.lr * lr_factor(scheduler.last_epoch, tcfg, steps_per_epoch)
    groups = optimizer.param_groups
    if all(b == tcfg.lr for b in scheduler.base_lrs) and all(g["lr"] == lr for g in groups):
        return
    scheduler.base_lrs = [tcfg.lr for _ in groups]
    for group in groups:
        group["initial_lr"], group["lr"] = tcfg.lr, lr
    scheduler._last_lr = [lr for _ in groups]


def _input_meta(model: torch.nn.Module, train_set: Dataset) -> dict[str, Any]:
    """Sensors, per-stream input shapes and normalisation statistics, recorded in every checkpoint."""
    shapes = train_set.input_shapes() if hasattr(train_set, "input_shapes") else {}
    stats = train_set.statistics() if hasattr(train_set, "statistics") else None
    return {"sensors": list(getattr(model, "sensors", []) or []), "shapes": shapes, "statistics": stats}


def _read_or_stop(tally: StepTally, epoch: int, last_ckpt: Path, bar: _progress) -> float | None:
    """Read the steps the tally holds (one host sync); a non-finite loss among them stops training.

    The optimiser has stepped on every step read here, so after a non-finite loss the weights in memory may be
    non-finite too; the error is raised before this epoch is validated or checkpointed, so nothing on disk holds
    them and the last good checkpoint is the one named.
    """
    loss, bad = tally.read()
    if bad is not None:
        bar.close()
        good = f"; last good checkpoint: {last_ckpt}" if last_ckpt.exists() else ""
        raise AdmbenchError(f"loss is {bad.value} at epoch {epoch + 1}, step {bad.step}: training stopped{good}")
    return loss


def _average_loss_grads(loss_fn: torch.nn.Module, world: int) -> None:
    """The loss's own learned weights (s_t, s_r) are not in DDP's model: average their gradients over the
    processes as DDP does the model's, so every process steps them alike (each kept its own values before)."""
    for p in loss_fn.parameters():
        if p.requires_grad and p.grad is not None:
            dist.all_reduce(p.grad)
            p.grad.div_(world)


def _all_reduce_mean(value: float) -> float:
    rank, world = _dist_info()
    if world == 1:
        return value
    t = torch.tensor([value], dtype=torch.float64)
    dist.all_reduce(t)
    return float(t.item() / world)


def _append_record(path: Path, record: dict[str, Any]) -> None:
    """One metrics.jsonl row, in one write, on disk before training goes on (a kill can tear only this row)."""
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(json_io.dumps(record) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def _read_history(path: Path, upto_epoch: int, checkpoint_record: str | None = None) -> list[dict[str, Any]]:
    """Metrics of the epochs a resumed run keeps, one row per epoch up to the checkpoint's, rewritten atomically.

    A damaged last line (half written by a kill, or not a row: its epoch not a positive integer) is dropped; rows
    of epochs after the checkpoint being resumed (a crashed epoch's, or those of a later checkpoint that was lost)
    are dropped; the checkpoint's own row is the copy the checkpoint holds (restored when the file lacks it or
    holds another). Each is logged; a damaged line before the last is an error naming it.
    """
    text = path.read_text(encoding="utf-8", errors="replace") if path.exists() else ""
    lines = text.splitlines()
    last = max((i for i, line in enumerate(lines) if line.strip()), default=-1)
    by_epoch: dict[int, dict[str, Any]] = {}
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
            torn = False
        except ValueError:
            row, torn = None, True
        epoch = row.get("epoch") if isinstance(row, dict) else None
        if isinstance(epoch, bool) or not isinstance(epoch, int) or epoch < 1:
            if i == last:
                log.warning("%s: dropped its %s last line", path,
                            "half-written" if torn else "damaged (its epoch is not a positive integer)")
                continue
            raise AdmbenchError(f"{path}: line {i + 1} is not a metrics row ({line[:60]!r}); the file is damaged "
                                "before its last line, remove that line to resume")
        by_epoch[epoch] = row  # a repeated epoch keeps its newest row
    later = sorted(e for e in by_epoch if e > upto_epoch)
    if later:
        log.warning("%s: dropped the rows of epoch(s) %s, after the checkpoint of epoch %d being resumed", path,
                    ", ".join(map(str, later)), upto_epoch)
    if checkpoint_record:
        own = json.loads(checkpoint_record)
        if upto_epoch not in by_epoch or json_io.dumps(by_epoch[upto_epoch]) != json_io.dumps(own):
            log.warning("%s: the row of epoch %d was %s; restored from its checkpoint", path, upto_epoch,
                        "missing" if upto_epoch not in by_epoch else "not the one the checkpoint holds")
            by_epoch[upto_epoch] = own
    rows = [by_epoch[e] for e in sorted(by_epoch) if e <= upto_epoch]
    write_text_atomic(path, "".join(json_io.dumps(r) + "\n" for r in rows))
    return rows


def _write_json(path: Path, obj: Any) -> None:
    write_text_atomic(path, json_io.dumps(obj, indent=2))


class _progress:
    """Progress within an epoch: a rich bar on a terminal; elsewhere (CI logs, pipes, files) one log line
    every ``every_s`` seconds, so a long epoch is never silent. Nothing when disabled."""

    def __init__(self, total: int, label: str, enabled: bool, every_s: float = 30.0, done: int = 0):
        import sys

        self.enabled, self.total, self.label, self.every_s = enabled, total, label, every_s
        self._p, self._done, self._last, self._loss = None, done, time.perf_counter(), math.nan
        if enabled and sys.stderr.isatty():
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            self._p = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                               TextColumn("loss {task.fields[loss]:.4f}  {task.fields[rate]:.1f} samples/s"),
                               TimeRemainingColumn(), transient=False)
            self._p.start()
            self._task = self._p.add_task(label, total=total, completed=done, loss=math.nan, rate=0.0)

    def update(self, loss: float | None, rate: float) -> None:
        """One step; ``loss`` is None on steps that do not read it (the last read value is shown)."""
        if not self.enabled:
            return
        if loss is not None:
            self._loss = float(loss)
        loss = self._loss
        self._done += 1
        if self._p is not None:
            self._p.update(self._task, advance=1, loss=loss, rate=rate)
        elif time.perf_counter() - self._last >= self.every_s and self._done < self.total:
            self._last = time.perf_counter()
            log.info("%s: step %d/%d, loss %.4f, %.1f samples/s", self.label, self._done, self.total, loss, rate)

    def close(self) -> None:
        if self._p is not None:
            self._p.stop()
            self._p = None
        elif self.enabled and self._done:   # off a terminal every epoch still ends in a line of the log
            log.info("%s: %d/%d steps, loss %.4f", self.label, self._done, self.total, self._loss)
