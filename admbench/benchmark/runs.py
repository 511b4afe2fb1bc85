"""`--runs` -> learned rows: run folders and seed sets expanded to (seed, checkpoint), grouped per method.

A method is one training configuration: runs whose configs differ only in ``train.seed`` are one row with one
replicate per seed (its mean ± std over seeds is reported). A seed set (`RUN/seeds.json`) gives its finished
seeds; a plain run folder gives its own seed. ``--seeds`` keeps only those training seeds (a seed asked for but
not trained is reported, not invented); a row left with none is an error.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path

from admbench.digests import canonical_json_sha256
from admbench.errors import AdmbenchError
from admbench.ownership import output_kind
from admbench.seed_sets import read_seed_set, seed_folder


def _config(run: Path) -> dict:
    from admbench.yaml_io import load_yaml

    path = run / "config.yaml"
    if not path.is_file():
        raise AdmbenchError(f"--runs {run}: no config.yaml; not a finished training run")
    cfg = load_yaml(path.read_text(), str(path))
    if not isinstance(cfg, dict) or "model" not in cfg or "train" not in cfg:
        raise AdmbenchError(f"--runs {run}: config.yaml is not a training config")
    return cfg


def _checkpoint(run: Path) -> Path:
    from admbench.checkpoints.files import resolve_checkpoint

    try:
        return resolve_checkpoint(run, "latest")
    except AdmbenchError as exc:
        raise AdmbenchError(f"--runs {run}: no checkpoint to predict with ({exc})") from None


def expand_run(path: Path) -> list[tuple[int, Path, dict]]:
    """(training seed, run folder, config) of each finished run in ``path`` (a run folder or a seed set)."""
    path = Path(path)
    if not path.is_dir():
        raise AdmbenchError(f"--runs {path}: no such folder")
    record = read_seed_set(path)
    if record is not None:
        runs = [(s, seed_folder(path, s)) for s in record["complete"]]
        if not runs:
            raise AdmbenchError(f"--runs {path}: a seed set with no finished seed")
    elif output_kind(path) == "run":
        runs = [(None, path)]
    else:
        raise AdmbenchError(f"--runs {path}: not an admbench training run (no run marker admbench_output.json "
                            "of kind 'run', no seeds.json)")
    out = []
    for seed, folder in runs:
        cfg = _config(folder)
        out.append((int(cfg["train"].get("seed", 0) if seed is None else seed), folder, cfg))
    return out


def _identity(cfg: dict) -> str:
    """The config without its seed: runs with equal identities are one method."""
    c = copy.deepcopy(cfg)
    c.get("train", {}).pop("seed", None)
    return canonical_json_sha256(c)[:12]


def learned_methods(runs: list[Path], seeds: list[int] | None, say: Callable[[str], None]) -> list:
    from admbench.benchmark.learned import AdmFusion
    from admbench.models.config import ModelConfig

    groups: dict[str, list[tuple[int, Path, dict, Path]]] = {}
    for root in runs:
        for seed, folder, cfg in expand_run(Path(root)):
            groups.setdefault(_identity(cfg), []).append((seed, folder, cfg, Path(root)))
    rows = []
    for members in groups.values():
        roots = list(dict.fromkeys(m[3].name for m in members))
        sensors = tuple(ModelConfig.from_dict(members[0][2]["model"]).sensors)
        name = "+".join(roots)
        by_seed: dict[int, Path] = {}
        for seed, folder, _, _ in members:
            if seed in by_seed:
                raise AdmbenchError(f"--runs: {folder} and {by_seed[seed]} are the same configuration and seed")
            by_seed[seed] = folder
        kept = sorted(s for s in by_seed if seeds is None or s in seeds)
        missing = sorted(set(seeds or ()) - set(by_seed))
        if missing:
            say(f"note: {name} has no training seed {', '.join(map(str, missing))} (trained: "
                f"{', '.join(map(str, sorted(by_seed)))}); using {', '.join(map(str, kept)) or 'none'}")
        if not kept:
            raise AdmbenchError(f"--seeds: none of the seeds asked for is trained in {name} "
                                f"(trained: {', '.join(map(str, sorted(by_seed)))})")
        checkpoints = {f"seed-{s}": _checkpoint(by_seed[s]) for s in kept}
        rows.append(AdmFusion(f"ADM-Fusion {members[0][2]['model'].get('sensors', '')} ({name})".replace("  ", " "),
                              f"adm-{name}", checkpoints, sensors,
                              f"{name}: training seeds {', '.join(map(str, kept))}; latest checkpoint"))
    return rows
