"""Seeds as a dimension of an experiment: one folder per seed beside a `seeds.json` index.

A seed set is a folder `ROOT/` holding `ROOT/seed-<n>/` (each an ordinary run or prediction folder)
and `ROOT/seeds.json`: which seeds were asked for, which finished, and the folder of each. Training,
prediction, evaluation and the routing experiment all read and write it through this module, and every
learned number over a seed set is reported per seed and as `aggregate` (mean, std, min, max, n).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from admbench import json_io
from admbench.atomic import write_text_atomic
from admbench.errors import AdmbenchError

#: Index file of a seed set.
SEEDS_FILE = "seeds.json"
#: Seeds a single command accepts (each seed is a whole training run).
MAX_SEEDS = 100


def parse_seeds(text: str | Sequence[int], option: str = "--seeds") -> list[int]:
    """``"0,1,2"`` (or ``"0-4"``, or a list) -> distinct non-negative seeds in the order given."""
    if not isinstance(text, str):
        items = [str(v) for v in text]
    else:
        items = [v.strip() for v in text.split(",") if v.strip()]
    seeds: list[int] = []
    for item in items:
        lo, sep, hi = item.partition("-")
        try:
            values = range(int(lo), int(hi) + 1) if sep and lo else [int(item)]
        except ValueError:
            raise AdmbenchError(f"{option} {text!r}: {item!r} is not a seed (integers, e.g. 0,1,2 or 0-4)") from None
        for v in values:
            if v < 0 or v > 2**31 - 1:
                raise AdmbenchError(f"{option} {text!r}: seed {v} is outside 0..2147483647")
            if v in seeds:
                raise AdmbenchError(f"{option} {text!r}: seed {v} is given twice")
            seeds.append(v)
            if len(seeds) > MAX_SEEDS:
                raise AdmbenchError(f"{option} {text!r}: more than {MAX_SEEDS} seeds")
    if not seeds:
        raise AdmbenchError(f"{option} {text!r}: no seed given")
    return seeds


def seed_folder(root: str | Path, seed: int) -> Path:
    """The folder of one seed inside a seed set."""
    return Path(root) / f"seed-{int(seed)}"


def write_seed_set(root: str | Path, seeds: Iterable[int], complete: Iterable[int] = (), **info: Any) -> Path:
    """Write (or update) the index of the seed set at ``root``; ``complete`` lists the finished seeds."""
    seeds = [int(s) for s in seeds]
    done = sorted(int(s) for s in complete)
    record = {"seeds": seeds, "complete": done, "folders": {str(s): seed_folder(".", s).name for s in seeds}, **info}
    path = Path(root) / SEEDS_FILE
    write_text_atomic(path, json_io.dumps(record, indent=2, default=str))
    return path


def read_seed_set(root: str | Path) -> dict[str, Any] | None:
    """The index of the seed set at ``root`` (None when ``root`` is not one); a broken index is an error."""
    path = Path(root) / SEEDS_FILE
    if not path.is_file():
        return None
    try:
        record = json.loads(path.read_text())
        seeds = [int(s) for s in record["seeds"]]
        record["complete"] = [int(s) for s in record.get("complete", [])]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise AdmbenchError(f"{path}: not a readable seed-set index ({exc})") from None
    record["seeds"] = seeds
    return record


def seed_folders(root: str | Path, *, complete_only: bool = True) -> dict[int, Path]:
    """Seed -> folder of the seed set at ``root``; with ``complete_only`` an unfinished seed is an error."""
    record = read_seed_set(root)
    if record is None:
        raise AdmbenchError(f"{root}: not a seed set (no {SEEDS_FILE})")
    missing = [s for s in record["seeds"] if s not in record["complete"]]
    if complete_only and missing:
        raise AdmbenchError(f"{root}: seed(s) {', '.join(map(str, missing))} did not finish; resume them first "
                            "(`admbench train ... --seeds ... --resume`, or rerun the command that made the set)")
    return {s: seed_folder(root, s) for s in record["seeds"]}


def aggregate(values: Iterable[float]) -> dict[str, float | int | None]:
    """mean, std (sample, ddof=1; 0 for one value), min, max and n of the finite ``values``.

    Non-finite values are left out and counted in ``n_nonfinite``, so one diverged seed shows instead
    of turning the mean into NaN. ``None`` is a non-finite value read back from JSON (written as null)."""
    vals = [math.nan if v is None else float(v) for v in values]
    finite = [v for v in vals if math.isfinite(v)]
    n = len(finite)
    if not n:
        return {"mean": None, "std": None, "min": None, "max": None, "n": 0, "n_nonfinite": len(vals)}
    mean = sum(finite) / n
    std = math.sqrt(sum((v - mean) ** 2 for v in finite) / (n - 1)) if n > 1 else 0.0
    return {"mean": mean, "std": std, "min": min(finite), "max": max(finite), "n": n,
            "n_nonfinite": len(vals) - n}
