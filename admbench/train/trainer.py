"""The training loop: AdamW, per-epoch validation through the eval stage, exact resume, DDP.

Determinism is what makes resume exact: the sample order of epoch e is a pure function of
(seed, e) (a `DistributedSampler`, also with one process), RNG states are checkpointed, and a
resumed run starts at the next epoch boundary with the same weights, optimiser and RNG state.
The same sampler makes a 2-process DDP run see the same global batches as one process.
"""

from __future__ import annotations

import json
import logging
import math
import os
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import torch
import torch.distributed as dist
from torch.utils.data import DataLoader, Dataset, DistributedSampler

from admbench.config import dump_config
from admbench.errors import AdmbenchError
from admbench.train.checkpoint import load_checkpoint, save_checkpoint, set_rng_state

log = logging.getLogger(__name__)
_EXPERT = re.compile(r"\.experts\.(\d+)\.")


@dataclass
class TrainResult:
    run_dir: Path
    epochs: int
    last_checkpoint: Path
    history: list[dict[str, Any]]


def _dist_info() -> tuple[int, int]:
    if dist.is_available() and dist.is_initialized():
        return dist.get_rank(), dist.get_world_size()
    return 0, 1


def to_model_batch(batch: dict[str, Any], device: torch.device) -> tuple[dict[str, Any], torch.Tensor]:
    """Collated dataset items -> (model input dict with ``valid``, target relative poses)."""
    inputs = {k: v.to(device, non_blocking=True) for k, v in batch["inputs"].items()}
    inputs["valid"] = {k: v.to(device) for k, v in batch["valid"].items()}
    return inputs, batch["target"].to(device)


def _sensor_order(cfg: dict[str, Any] | None) -> list[str] | None:
    if not cfg or "model" not in cfg:
        return None
    from admbench.models.config import ModelConfig

    return list(ModelConfig.from_dict(cfg["model"]).sensors)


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


def init_from_checkpoint(model: torch.nn.Module, path: Path) -> dict[str, list[str]]:
    """Load every parameter whose name and shape match (fine-tuning across datasets / sensor sets).

    Per-sensor weights are matched by sensor name, not position (see `remap_sensors`).
    """
    ckpt = load_checkpoint(path)
    state = ckpt["model"]
    src, dst = _sensor_order(ckpt["config"]), list(getattr(model, "sensors", []) or [])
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
            "not_in_checkpoint": not_in_ckpt, "unused_from_checkpoint": unused}


def train(
    cfg: dict[str, Any],
    run_dir: Path,
    *,
    model: torch.nn.Module,
    loss_fn: torch.nn.Module,
    train_set: Dataset,
    validate: Callable[[torch.nn.Module, int], dict[str, float]] | None = None,
    resume: bool = False,
    init_from: Path | None = None,
    epochs: int | None = None,
    progress: bool = True,
    on_epoch: Callable[[dict[str, Any]], None] | None = None,
) -> TrainResult:
    """Train ``model`` on ``train_set`` into ``run_dir`` (config, metrics.jsonl, checkpoints/, latest)."""
    tcfg = cfg["train"]
    rank, world = _dist_info()
    device = torch.device(tcfg.get("device", "cpu"))
    run_dir = Path(run_dir)
    ckpt_dir = run_dir / "checkpoints"
    epochs = int(epochs if epochs is not None else tcfg["epochs"])
    global_batch = int(tcfg["batch_size"])
    if global_batch % world:
        raise AdmbenchError(f"batch_size {global_batch} is not divisible by the {world} processes")
    seed = int(tcfg.get("seed", 0))

    model.to(device)
    loss_fn.to(device)
    params = list(model.parameters()) + [p for p in loss_fn.parameters() if p.requires_grad]
    optimizer = torch.optim.AdamW(params, lr=float(tcfg["lr"]), weight_decay=float(tcfg.get("weight_decay", 0.01)))

    start_epoch, step, history = 0, 0, []
    if resume:
        ckpt = load_checkpoint(run_dir)
        model.load_state_dict(ckpt["model"])
        loss_fn.load_state_dict(ckpt["extra"]["loss"])
        optimizer.load_state_dict(ckpt["optimizer"])
        set_rng_state(ckpt["rng"])
        start_epoch, step = ckpt["epoch"], ckpt["step"]
        history = _read_history(run_dir / "metrics.jsonl", start_epoch)
        if rank == 0:
            log.info("resumed %s at epoch %d (step %d)", ckpt["path"], start_epoch, step)
    else:
        torch.manual_seed(seed)
        if init_from is not None:
            report = init_from_checkpoint(model, init_from)
            if rank == 0:
                _write_json(run_dir / "init_from.json", {"checkpoint": str(init_from), **report})
                log.warning("init from %s: %d tensors loaded, %d shape mismatch, %d not in checkpoint",
                            init_from, len(report["loaded"]), len(report["shape_mismatch"]),
                            len(report["not_in_checkpoint"]))
        if rank == 0:
            run_dir.mkdir(parents=True, exist_ok=True)
            dump_config(cfg, run_dir / "config.yaml")
            (run_dir / "metrics.jsonl").write_text("")

    train_model = model
    if world > 1:
        train_model = torch.nn.parallel.DistributedDataParallel(model)
    sampler = DistributedSampler(train_set, num_replicas=world, rank=rank, shuffle=True, seed=seed, drop_last=True)
    loader = DataLoader(train_set, batch_size=global_batch // world, sampler=sampler, drop_last=True,
                        num_workers=int(tcfg.get("num_workers", 0)),
                        persistent_workers=False)
    if len(loader) == 0:
        raise AdmbenchError(f"training set of {len(train_set)} windows is smaller than one batch of {global_batch}")

    last_ckpt = ckpt_dir / f"epoch_{start_epoch:04d}.pt"
    for epoch in range(start_epoch, epochs):
        sampler.set_epoch(epoch)
        if hasattr(train_set, "set_epoch"):
            train_set.set_epoch(epoch)  # seeded augmentation of this epoch (workers are re-created per epoch)
        model.train()
        t0, seen, loss_sum, terms_sum = time.perf_counter(), 0, 0.0, {}
        bar = _progress(len(loader), f"epoch {epoch + 1}/{epochs}", enabled=progress and rank == 0)
        for batch in loader:
            inputs, target = to_model_batch(batch, device)
            out = train_model(inputs)
            losses = loss_fn(out, target)
            loss = losses["total"]
            if not torch.isfinite(loss):
                bar.close()
                good = f"; last good checkpoint: {last_ckpt}" if last_ckpt.exists() else ""
                raise AdmbenchError(f"loss is {loss.item()} at epoch {epoch + 1}, step {step}: training stopped{good}")
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            clip = tcfg.get("grad_clip")
            if clip:
                torch.nn.utils.clip_grad_norm_(params, float(clip))
            optimizer.step()
            step += 1
            seen += target.shape[0] * world
            loss_sum += float(loss.detach())
            for k, v in losses.items():
                terms_sum[k] = terms_sum.get(k, 0.0) + float(v.detach())
            bar.update(loss=float(loss.detach()), rate=seen / max(time.perf_counter() - t0, 1e-9))
        bar.close()
        n = len(loader)
        losses_mean = {k: _all_reduce_mean(v / n) for k, v in terms_sum.items()}
        record = {"epoch": epoch + 1, "step": step, "loss": losses_mean["total"],
                  **{f"loss/{k}": v for k, v in losses_mean.items() if k != "total"},
                  "samples_per_s": seen / (time.perf_counter() - t0), "lr": optimizer.param_groups[0]["lr"]}
        if validate is not None and rank == 0:
            model.eval()
            with torch.no_grad():
                record.update({f"val/{k}": v for k, v in validate(model, epoch + 1).items()})
        history.append(record)
        if rank == 0:
            last_ckpt = save_checkpoint(ckpt_dir / f"epoch_{epoch + 1:04d}.pt", model=model, optimizer=optimizer,
                                        epoch=epoch + 1, step=step, config=cfg,
                                        extra={"loss": loss_fn.state_dict(), "record": json.dumps(record)})
            with open(run_dir / "metrics.jsonl", "a") as fh:
                fh.write(json.dumps(record) + "\n")
            if on_epoch is not None:
                on_epoch(record)
        else:
            last_ckpt = ckpt_dir / f"epoch_{epoch + 1:04d}.pt"
        if world > 1:
            dist.barrier()
    return TrainResult(run_dir=run_dir, epochs=epochs, last_checkpoint=last_ckpt, history=history)


def _all_reduce_mean(value: float) -> float:
    rank, world = _dist_info()
    if world == 1:
        return value
    t = torch.tensor([value], dtype=torch.float64)
    dist.all_reduce(t)
    return float(t.item() / world)


def _read_history(path: Path, upto_epoch: int) -> list[dict[str, Any]]:
    """Metrics of the epochs a resumed run keeps; later lines (from a crashed epoch) are dropped."""
    if not path.exists():
        return []
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    rows = [r for r in rows if r["epoch"] <= upto_epoch]
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return rows


def _write_json(path: Path, obj: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2))
    os.replace(tmp, path)


class _progress:
    """A rich progress bar with loss and samples/s (silent when disabled)."""

    def __init__(self, total: int, label: str, enabled: bool):
        self.enabled = enabled
        if enabled:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            self._p = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                               TextColumn("loss {task.fields[loss]:.4f}  {task.fields[rate]:.1f} samples/s"),
                               TimeRemainingColumn(), transient=False)
            self._p.start()
            self._task = self._p.add_task(label, total=total, loss=math.nan, rate=0.0)

    def update(self, loss: float, rate: float) -> None:
        if self.enabled:
            self._p.update(self._task, advance=1, loss=loss, rate=rate)

    def close(self) -> None:
        if self.enabled and self._p is not None:
            self._p.stop()
            self._p = None
