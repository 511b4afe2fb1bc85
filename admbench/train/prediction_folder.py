"""What a prediction is made from (its request and checkpoint identity), and prediction over a training seed set.

`run_prediction` writes one prediction folder (see `admbench.eval.prediction_folder` for the format);
`predict_seed_set` runs it once per seed of a training seed set into ``OUT/seed-N/`` and indexes them in
``OUT/seeds.json`` (a seed is listed as complete once its folder's completion record is written).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

from admbench.config.fields import default_of
from admbench.config.train import TrainConfig
from admbench.digests import canonical_json_sha256, file_sha256
from admbench.errors import AdmbenchError
from admbench.seed_sets import read_seed_set, seed_folder, seed_folders, write_seed_set


def config_sha256(cfg: dict[str, Any]) -> str:
    """SHA-256 of a config, independent of key order."""
    return canonical_json_sha256(cfg)


def checkpoint_identity(path: Path, ckpt: dict[str, Any]) -> dict[str, Any]:
    """Which checkpoint a prediction used: path, epoch, step, content hash, size and config hash."""
    path = Path(path).resolve()
    return {"path": str(path), "epoch": int(ckpt.get("epoch", -1)), "step": int(ckpt.get("step", -1)),
            "sha256": file_sha256(path), "bytes": path.stat().st_size,
            "config_sha256": config_sha256(ckpt.get("config") or {})}


def store_sequences(data) -> tuple[list[str], list[dict[str, Any]]]:
    """The dataset's sequences in order, and per store its path, dataset (its pose frame convention, for plots)
    and each predicted sequence's content hash."""
    names = [name for _, name in data.sequence_names]
    stores: list[dict[str, Any]] = []
    for si in range(len(data.paths)):
        store = data.store(si)
        stores.append({"path": str(Path(store.path).resolve()), "dataset": store.attrs.get("dataset"),
                       "content_hash": {name: store[name].attrs.get("content_hash")
                                        for i, name in data.sequence_names if i == si}})
    return names, stores


def prediction_request(checkpoint: Path, ckpt: dict[str, Any], data, degrade: Sequence[str],
                       degrade_span: int | None) -> dict[str, Any]:
    """The request a prediction folder's marker names; its ``identity`` decides whether a rerun may reuse it."""
    ident = checkpoint_identity(checkpoint, ckpt)
    names, stores = store_sequences(data)
    content = {}
    for store in stores:   # a store written without content hashes is known by its path instead
        for name, digest in store["content_hash"].items():
            content[name] = digest or f"path:{store['path']}"
    degrade = [str(d) for d in degrade]
    return {"checkpoint": ident, "sequences": names, "stores": stores, "degrade": degrade,
            "degrade_span": degrade_span,
            "identity": {"checkpoint_sha256": ident["sha256"], "sequences": names, "store_content": content,
                         "degrade": degrade, "degrade_span": degrade_span}}


def refuse_seed_set(path: Path) -> None:
    """A training seed set is not one checkpoint: say so instead of 'no latest pointer'."""
    if Path(path).is_dir() and read_seed_set(path) is not None:
        raise AdmbenchError(f"{path}: is a training seed set, not one run; `admbench predict {path} STORE OUT` "
                            "predicts every seed (admbench.train.prediction_folder.predict_seed_set)")


def predict_seed_set(run_set: Path, stores: Sequence[Path], out: Path, *, sequences: Sequence[str] | None = None,
                     plots: bool = True, device: str | None = default_of(TrainConfig, "device"),
                     which: str = "latest",
                     degrade: Sequence[str] = (), degrade_span: int | None = None, overwrite: bool = False,
                     on_seed=None) -> dict[int, list]:
    """Predict every seed of the training seed set ``run_set`` into ``out/seed-N`` (ordinary prediction folders).

    ``out`` gets a marker of kind ``prediction-seed-set`` first and `seeds.json` listing the seeds done so
    far after each one; a rerun of the same command redoes the folders. Every seed of ``run_set`` must have
    finished training. Returns seed -> that seed's `SequencePrediction` list.
    """
    from admbench.eval import prediction_folder as pf
    from admbench.train.checkpoint import resolve_checkpoint
    from admbench.train.run import run_prediction

    run_set, out = Path(run_set), Path(out)
    runs = seed_folders(run_set)          # an unfinished training seed is an error naming it
    checkpoints = {seed: resolve_checkpoint(folder, which) for seed, folder in runs.items()}
    seeds = list(runs)
    store_paths = [str(Path(s).resolve()) for s in stores]
    seqs = None if sequences is None else [str(s) for s in sequences]
    degrade = [str(d) for d in degrade]
    request = {"checkpoint": {"path": str(run_set.resolve())}, "seeds": seeds, "sequences": seqs,
               "stores": store_paths, "degrade": degrade, "degrade_span": degrade_span, "which": which,
               "identity": {"seeds": seeds,
                            "checkpoints": {str(s): file_sha256(c) for s, c in checkpoints.items()},
                            "sequences": seqs, "stores": store_paths, "degrade": degrade,
                            "degrade_span": degrade_span}}
    pf.prepare(out, request, kind=pf.SET_KIND, overwrite=overwrite, inputs=[run_set, *stores])
    info = {"training_seed_set": str(run_set.resolve()), "checkpoint": which}
    done: list[int] = []
    write_seed_set(out, seeds, done, **info)
    results: dict[int, list] = {}
    for seed in seeds:
        results[seed] = run_prediction(checkpoints[seed], stores, seed_folder(out, seed), sequences=sequences,
                                       plots=plots, device=device, degrade=degrade,
                                       degrade_span=degrade_span)
        done.append(seed)
        write_seed_set(out, seeds, done, **info)
        if on_seed is not None:
            on_seed(seed, results[seed])
    return results

