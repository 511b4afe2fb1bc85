"""Which checkpoints a run keeps: the `best` pointer by a validation metric, and pruning to the last N.

`checkpoints/best` is a one-line pointer like `latest`; `checkpoints/best.json` says by which metric and
value it won. Lower is better for every metric (drift, ATE, RPE, loss). `metrics.jsonl` remains the record
of every epoch; pruning removes only checkpoint files, never best or latest.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

from admbench import json_io
from admbench.atomic import write_text_atomic

BEST = "best"
AUTO_METRICS = ("val/t_rel_percent", "val/ate_raw_m")
_EPOCH_FILE = re.compile(r"^epoch_(\d+)\.pt$")


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)


class BestTracker:
    """Keeps `checkpoints/best` on the epoch with the lowest metric."""

    def __init__(self, ckpt_dir: Path, metric: str = "auto"):
        self.ckpt_dir, self.metric = Path(ckpt_dir), metric
        path = self.ckpt_dir / f"{BEST}.json"
        self.state: dict[str, Any] | None = json.loads(path.read_text()) if path.is_file() else None

    def _metric_of(self, record: dict[str, Any]) -> str | None:
        """The metric an epoch is judged by: `auto` takes t_rel where both records have it, else ATE."""
        if self.metric != "auto":
            return self.metric if _finite(record.get(self.metric)) else None
        best = self.state["record"] if self.state else record
        for name in AUTO_METRICS:
            if _finite(record.get(name)) and _finite(best.get(name)):
                return name
        return None

    def update(self, record: dict[str, Any], checkpoint: Path) -> bool:
        """Point `best` at ``checkpoint`` when ``record`` beats the best so far; True when it did."""
        name = self._metric_of(record)
        if name is None:
            return False
        previous = self.state["record"].get(name) if self.state else None
        if _finite(previous) and previous <= record[name]:
            return False
        self.state = {"checkpoint": Path(checkpoint).name, "epoch": record["epoch"], "metric": name,
                      "value": record[name], "record": {k: record.get(k) for k in (*AUTO_METRICS, "epoch",
                                                                                   self.metric) if k in record}}
        write_text_atomic(self.ckpt_dir / f"{BEST}.json", json_io.dumps(self.state, indent=2))
        write_text_atomic(self.ckpt_dir / BEST, Path(checkpoint).name + "\n")
        return True

    @property
    def checkpoint(self) -> str | None:
        return self.state["checkpoint"] if self.state else None


def prune_checkpoints(ckpt_dir: Path, keep_last: int | None, protect: set[str]) -> list[Path]:
    """Delete epoch checkpoints older than the newest ``keep_last``, except those named in ``protect``."""
    if not keep_last:
        return []
    files = sorted((int(m.group(1)), p) for p in Path(ckpt_dir).iterdir() if (m := _EPOCH_FILE.match(p.name)))
    removed = []
    for _, path in files[:-keep_last]:
        if path.name not in protect:
            path.unlink()
            removed.append(path)
    return removed

