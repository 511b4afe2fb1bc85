"""The name each scored run carries outside admbench: evo result files' `est_name` and plot legends.

`evo_res` refuses results whose `est_name`s repeat, and a prediction folder is usually called `preds/` or
`OUT/trajectories` whatever run it came from, so the default name is the run's: the training run folder
of the checkpoint an `admbench predict` folder records (a training seed set's name plus `/seed-N` for one
of its seeds), else the folder's own name (`X` for `X/trajectories`). `eval --name` overrides it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from admbench.errors import ConfigError
from admbench.output_paths import check_label

#: Folder of a training run that holds its checkpoints.
CHECKPOINTS = "checkpoints"


def _run_of_checkpoint(record: dict) -> str | None:
    """The training run folder's name of the checkpoint a completion record names (None if not in a run)."""
    path = Path(str((record.get("checkpoint_identity") or {}).get("path") or record.get("checkpoint") or ""))
    parents = list(path.parents)
    for i, folder in enumerate(parents[:-1]):
        if folder.name == CHECKPOINTS:
            run = parents[i + 1]
            if run.name.startswith("seed-") and run.parent.name:
                return f"{run.parent.name}/{run.name}"
            return run.name or None
    return None


def _degradation(record: dict) -> str:
    degrade = ((record.get("request") or {}).get("degrade")) or []
    return f" ({', '.join(str(d) for d in degrade)})" if degrade else ""


def default_name(source) -> str:
    """A run's default name (see the module docstring); ``source`` is a `PredictionSource`."""
    if source.record is not None:
        run = _run_of_checkpoint(source.record)
        if run:
            return run + _degradation(source.record)
    return source.label


def run_names(sources: Sequence, names: Sequence[str] | None = None) -> dict[str, str]:
    """Source label -> name: one ``names`` entry per source (or per given path, whose seeds get `/seed-N`),
    else each source's default; repeats get `-2`, `-3`, ... so that every name is unique."""
    names = [check_label(n, "--name") for n in (names or []) if n]
    given = list(dict.fromkeys(s.given for s in sources))
    if names and len(names) not in (len(sources), len(given)):
        raise ConfigError(f"--name: give one name per run ({len(given)} given), got {len(names)}: "
                          f"{', '.join(names)}")
    out: dict[str, str] = {}
    seen: dict[str, int] = {}
    for i, s in enumerate(sources):
        if not names:
            name = default_name(s)
        elif len(names) == len(sources):
            name = names[i]
        else:
            name = names[given.index(s.given)] + (f"/seed-{s.seed}" if s.seed is not None else "")
        seen[name] = seen.get(name, 0) + 1
        out[s.label] = name if seen[name] == 1 else f"{name}-{seen[name]}"
    return out
