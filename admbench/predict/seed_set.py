"""Prediction over a training seed set.

`run_prediction` writes one prediction folder (see `admbench.predict.folder` for the format);
`predict_seed_set` runs it once per seed of a training seed set into ``OUT/seed-N/`` and indexes them in
``OUT/seeds.json`` (a seed is listed as complete once its folder's completion record is written).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from admbench.checkpoints.files import resolve_checkpoint
from admbench.config.fields import default_of
from admbench.config.train import TrainConfig
from admbench.predict import folder as pf
from admbench.predict import run as predict_run  # looked up at call time, so one definition serves every caller
from admbench.predict.folder import file_sha256
from admbench.seed_sets import seed_folder, seed_folders, write_seed_set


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
        results[seed] = predict_run.run_prediction(checkpoints[seed], stores, seed_folder(out, seed),
                                                   sequences=sequences, plots=plots, device=device, degrade=degrade,
                                                   degrade_span=degrade_span)
        done.append(seed)
        write_seed_set(out, seeds, done, **info)
        if on_seed is not None:
            on_seed(seed, results[seed])
    return results
