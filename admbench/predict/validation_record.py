"""RUN/validation.json: what a run's `best` checkpoint was chosen on, written by training and read by prediction
(which refuses `best` on the frames it was selected with)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from admbench.windows.dataset import WindowDataset

VALIDATION_RECORD = "validation.json"


def write_validation_record(run_dir: Path, val_set: WindowDataset | None) -> dict[str, Any]:
    """RUN/validation.json: what `best` was chosen on (the rule, each store's sequences and frame ranges), so
    that a prediction can refuse `best` on the frames it was selected with."""
    from admbench import json_io
    from admbench.atomic import write_text_atomic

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
