"""One ordinary training run per seed inside a seed set: ``ROOT/seed-N``, indexed by ``ROOT/seeds.json``.

`train_seeds` trains the seeds one after another (``train.seed`` set to each), each through
`run_training` into its own run folder with its own marker and writer lock, and keeps the index
(`admbench.seed_sets`) up to date as each seed finishes: which seeds were asked for and finished,
the config, each seed's last-epoch metrics and best checkpoint, and their `aggregate`.

- ``ROOT`` carries the ownership marker of kind ``seed-set``. Without ``resume`` or ``overwrite`` a
  seed whose folder already holds a run is refused; ``resume`` resumes the unfinished seeds (a seed killed
  before its first checkpoint starts again) and skips the finished ones; ``overwrite`` clears the whole set.
- Several processes (or machines sharing the folder) may train different seeds of one set at once: each
  seed folder is locked by the process training it (the same seed twice fails at once naming the holder),
  and the index is updated under ``ROOT``'s lock, held only for the update, merging what the others wrote.
  A new seed joins a set only with the config the set's other seeds were trained with (seed, epochs and
  device aside).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import re
import shutil
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from admbench.errors import AdmbenchError
from admbench.ownership import check_replaceable, output_kind, read_marker, write_marker
from admbench.seed_sets import aggregate, parse_seeds, read_seed_set, seed_folder, write_seed_set
from admbench.train.run_folder import (
    RUN,
    SEED_SET,
    RunFolderError,
    contents,
    folder_lock,
    has_checkpoint,
    on_rank0,
    unwritable,
)

if TYPE_CHECKING:
    from admbench.config.sections import Sections
    from admbench.train.request import TrainingRequest

log = logging.getLogger(__name__)

#: Config keys that may differ between the seeds of one set.
PER_SEED_KEYS = ("train.seed", "train.epochs", "train.device")
#: How long an index update waits for another process's (short) hold of the set's lock.
INDEX_WAIT_S = 60.0
_EPOCH_FILE = re.compile(r"^epoch_(\d+)\.pt$")


def seed_config(sections: Sections, seed: int) -> Sections:
    """``sections`` with ``train.seed`` set to ``seed`` (everything else as given)."""
    return sections.with_values({"train.seed": int(seed)})


def _checkpoint_epoch(run: Path) -> int | None:
    """Epoch of a run's latest checkpoint (from the pointer's file name; the file itself when it is not standard)."""
    if not has_checkpoint(run):
        return None
    name = (run / "checkpoints" / "latest").read_text().strip()
    match = _EPOCH_FILE.match(name)
    if match:
        return int(match.group(1))
    from admbench.checkpoints.files import load_checkpoint

    return int(load_checkpoint(run)["epoch"])


def _run_config(run: Path) -> dict[str, Any] | None:
    path = run / "config.yaml"
    if not path.is_file():
        return None
    from admbench.yaml_io import load_yaml

    cfg = load_yaml(path.read_text(), str(path), error=AdmbenchError)
    return cfg if isinstance(cfg, dict) else None


def seed_status(run: Path, epochs: int | None) -> str:
    """``new`` (nothing there), ``done`` (trained to ``epochs``, else to its own train.epochs), ``partial``
    (a checkpoint short of that), ``restart`` (a run marker but no checkpoint: stopped in its first epoch),
    ``foreign`` (something else)."""
    if not contents(run):
        return "new"
    epoch = _checkpoint_epoch(run)
    if epoch is None:
        marker = read_marker(run)
        return "restart" if marker and marker.get("admbench_output") == RUN else "foreign"
    target = epochs
    if target is None:
        own = _run_config(run) or {}
        target = int((own.get("train") or {}).get("epochs", 0)) or None
    return "done" if target is not None and epoch >= target else "partial"


def seed_result(run: Path) -> dict[str, Any]:
    """What a seed's run reached: its last epoch's loss terms and validation metrics, and its best checkpoint."""
    rows = []
    path = run / "metrics.jsonl"
    if path.is_file():
        for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
            try:
                rows.append(json.loads(line))
            except ValueError:
                continue
    last = rows[-1] if rows else {}
    keep = {k: v for k, v in last.items()
            if k in ("epoch", "loss") or k.startswith(("loss/", "val/"))}
    best = None
    best_file = run / "checkpoints" / "best.json"
    if best_file.is_file():
        try:
            state = json.loads(best_file.read_text())
            best = {k: state.get(k) for k in ("metric", "value", "epoch", "checkpoint")}
        except ValueError:
            best = None
    return {"folder": run.name, "epochs": last.get("epoch"), "last": keep, "best": best}


#: Validation entries that are counts, not results (left out of the aggregate).
NOT_AGGREGATED = ("val/drift_segments",)


def aggregate_results(results: dict[str, dict[str, Any]], seeds: Iterable[int]) -> dict[str, dict[str, Any]]:
    """Per metric (the last epoch's ``loss`` and every ``val/*``; ``best/<metric>``), the `aggregate` over ``seeds``."""
    values: dict[str, list[float]] = {}
    for seed in seeds:
        res = results.get(str(seed))
        if not res:
            continue
        for key, value in (res.get("last") or {}).items():
            if value is None:   # a non-finite value, written as null in metrics.jsonl: counted as non-finite
                value = math.nan
            if (key == "loss" or key.startswith("val/")) and key not in NOT_AGGREGATED \
                    and isinstance(value, (int, float)) and not isinstance(value, bool):
                values.setdefault(key, []).append(float(value))
        best = res.get("best") or {}
        if isinstance(best.get("value"), (int, float)) and best.get("metric"):
            values.setdefault(f"best/{best['metric']}", []).append(float(best["value"]))
    order = sorted(values, key=lambda k: (k != "loss", k.startswith("best/"), k))
    return {key: aggregate(values[key]) for key in order}


def _without_per_seed_keys(cfg: dict[str, Any]) -> dict[str, Any]:
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in cfg.items()}
    for key in PER_SEED_KEYS:
        section, name = key.split(".")
        if isinstance(out.get(section), dict):
            out[section].pop(name, None)
    return out


def _check_same_config(root: Path, cfg: dict[str, Any], seeds: Sequence[int]) -> None:
    """A new seed joins a set only with the config its other seeds were trained with."""
    from admbench.train.config import config_differences

    for other in sorted(root.glob("seed-*")):
        if other.name in {seed_folder(root, s).name for s in seeds}:
            continue
        own = _run_config(other)
        if own is None:
            continue
        diff = config_differences(_without_per_seed_keys(cfg), _without_per_seed_keys(own))
        if diff:
            raise RunFolderError(f"{root}: this seed set was trained with another config ({other.name} differs in: "
                                 f"{'; '.join(diff[:5])}{'; ...' if len(diff) > 5 else ''}); choose another --out, "
                                 "or --overwrite to replace the set")
        return


def _hold_briefly(root: Path):
    """``ROOT``'s lock, waiting while another process holds it (it is only ever held for a moment)."""
    lock = folder_lock(root, SEED_SET)
    deadline = time.monotonic() + INDEX_WAIT_S
    while True:
        try:
            lock.acquire()
            return lock
        except RunFolderError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)
        except OSError as exc:
            raise unwritable(root, exc) from None


class _Index:
    """Updates of ``ROOT/seeds.json`` under ``ROOT``'s lock, merged with what other processes wrote."""

    def __init__(self, root: Path, info: dict[str, Any]):
        self.root, self.info = root, info

    def update(self, seeds: Sequence[int] = (), done: Iterable[int] = (), undone: Iterable[int] = (),
               results: dict[int, dict[str, Any]] | None = None) -> dict[str, Any]:
        lock = _hold_briefly(self.root)
        try:
            return self._merge(seeds, done, undone, results or {})
        except OSError as exc:
            raise unwritable(self.root, exc) from None
        finally:
            lock.release()

    def _merge(self, seeds, done, undone, results) -> dict[str, Any]:
        record = read_seed_set(self.root) or {}
        all_seeds = list(record.get("seeds", []))
        all_seeds += [int(s) for s in seeds if int(s) not in all_seeds]
        complete = (set(record.get("complete", [])) - {int(s) for s in undone}) | {int(s) for s in done}
        merged = {**(record.get("results") or {}), **{str(s): r for s, r in results.items()}}
        complete_sorted = sorted(s for s in complete if s in all_seeds)
        info = {**{k: v for k, v in record.items() if k not in ("seeds", "complete", "folders", "results",
                                                                 "aggregate")}, **self.info}
        write_seed_set(self.root, all_seeds, complete_sorted, **info, results=merged,
                       aggregate=aggregate_results(merged, complete_sorted))
        return read_seed_set(self.root)


def _prepare_root(root: Path, seeds: list[int], cfg: dict[str, Any], epochs: int | None, *, resume: bool,
                  overwrite: bool, inputs: list[Path], info: dict[str, Any]) -> dict[int, str]:
    """Check, (clear,) mark and index the seed set; returns each asked seed's status."""
    if root.exists() and not root.is_dir():
        raise RunFolderError(f"{root}: is a file, not a seed-set folder; choose another --out")
    if root.is_symlink() and overwrite:
        check_replaceable(root, SEED_SET, inputs)  # refuses links, in its words
    lock = _hold_briefly(root)
    try:
        if lock.notice:
            log.warning("%s", lock.notice)
        entries = contents(root)
        if entries:
            kind = output_kind(root)
            if overwrite:
                check_replaceable(root, SEED_SET, inputs)
                for run in sorted(root.glob("seed-*")):
                    if run.is_dir():
                        folder_lock(run).check_free()  # a seed still training elsewhere: refused, nothing deleted
            elif kind != SEED_SET:
                what = "holds a single run" if kind == RUN else "exists and is not empty"
                raise RunFolderError(f"{root}: {what}, not a seed set; choose another --out for --seeds")
        elif resume:
            raise RunFolderError(f"{root}: no seed set to resume here; train without --resume into a new --out")
        if overwrite and entries:
            for item in contents(root):
                if item.is_dir() and not item.is_symlink():
                    shutil.rmtree(item)
                else:
                    item.unlink()
            log.warning("%s: cleared the previous seed set (--overwrite)", root)
        status = {s: seed_status(seed_folder(root, s), epochs) for s in seeds}
        foreign = [s for s in seeds if status[s] == "foreign"]
        if foreign:
            raise RunFolderError(f"{root}: {', '.join(seed_folder(root, s).name for s in foreign)} hold(s) something "
                                 "that is not an admbench run; move it away")
        started = [s for s in seeds if status[s] != "new"]
        if started and not resume:
            raise RunFolderError(f"{root}: seed(s) {', '.join(map(str, started))} already have runs in this seed set; "
                                 "pass --resume to continue them (finished seeds are skipped) or --overwrite to "
                                 "replace the whole set")
        if any(status[s] == "new" for s in seeds):
            _check_same_config(root, cfg, seeds)
        if read_marker(root) is None:
            write_marker(root, SEED_SET, config=info.get("config", ""))
    except OSError as exc:
        raise unwritable(root, exc) from None
    finally:
        lock.release()
    return status


def train_seeds(sections: Sections, request: TrainingRequest, seeds: str | Sequence[int],
                on_seed: Callable[[int, dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Train one run per seed into ``request.run_dir/seed-N`` (one after another) and return the seed set's index.

    Every seed's `run_training` gets ``request`` with its own run folder (``stores``, ``epochs``, ``init_from``,
    ``device``, ... as given). ``request.resume``: resume unfinished seeds, skip finished ones;
    ``request.overwrite``: clear the whole set first. ``on_seed(seed, result)`` is called as each seed finishes
    (or is skipped as finished). The returned dict is ``seeds.json`` (seeds, complete, folders, config, results
    per seed, aggregate) plus ``trained`` and ``skipped`` (this call's seeds).
    """
    from admbench.train.run import run_training
    from admbench.train.trainer import _dist_info

    resume, overwrite = request.resume, request.overwrite
    if resume and overwrite:
        raise RunFolderError("--resume and --overwrite exclude each other: resume continues the seed set, "
                             "overwrite replaces it")
    root = Path(request.run_dir)
    seeds = parse_seeds(seeds)
    epochs = request.epochs
    inputs = [Path(p) for p in (*request.stores, *request.val_stores)]
    if request.init_from is not None:
        inputs.append(Path(request.init_from))
    info = {"config": request.config_name or "", "kind": "training"}
    rank, world = _dist_info()
    cfg = sections.to_dict()   # compared with the config.yaml of the set's other seeds
    status = on_rank0(lambda: _prepare_root(root, seeds, cfg, epochs, resume=resume, overwrite=overwrite,
                                            inputs=inputs, info=info), rank, world)
    index = _Index(root, info)
    on_rank0(lambda: index.update(seeds=seeds), rank, world)
    trained, skipped = [], []
    for seed in seeds:
        run = seed_folder(root, seed)
        state = status[seed] if status else seed_status(run, epochs)
        if state == "done":
            log.info("seed %d: already trained (%s), skipped", seed, run)
            skipped.append(seed)
        else:
            on_rank0(lambda seed=seed: index.update(undone=[seed]), rank, world)
            log.info("seed %d: %s %s", seed, {"partial": "resuming", "restart": "restarting"}.get(state, "training"),
                     run)
            run_training(seed_config(sections, seed),
                         dataclasses.replace(request, run_dir=run, resume=state == "partial",
                                             overwrite=state == "restart"))
            trained.append(seed)
        result = seed_result(run) if rank == 0 else {}
        on_rank0(lambda seed=seed, result=result: index.update(done=[seed], results={seed: result}), rank, world)
        if on_seed is not None and rank == 0:
            on_seed(seed, result)
    record = (read_seed_set(root) or {}) if rank == 0 else {}
    return {**record, "trained": trained, "skipped": skipped}
