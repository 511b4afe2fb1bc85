"""One readable line per finished epoch, shared by `admbench train`, the demo and the routing experiment
(the metrics row itself is in ``metrics.jsonl``; this is what a person reads)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any


def _num(value: Any, fmt: str) -> str:
    return "n/a" if value is None or (isinstance(value, float) and not math.isfinite(value)) else format(value, fmt)


def describe_epoch(record: Mapping[str, Any], epochs: int | None = None, *, detail: bool = False) -> str:
    """``epoch 3/5: loss 0.1234, 8.5 samples/s, val ATE 2.10 m, RPE 0.123 m / 0.456 deg`` (+ lr and seconds
    with ``detail``). Validation figures appear only when the epoch was validated."""
    head = f"epoch {record['epoch']}" + (f"/{epochs}" if epochs else "")
    parts = [f"loss {_num(record.get('loss'), '.4f')}", f"{_num(record.get('samples_per_s'), '.1f')} samples/s"]
    if "val/ate_raw_m" in record:
        parts.append(f"val ATE {_num(record['val/ate_raw_m'], '.2f')} m, RPE "
                     f"{_num(record.get('val/rpe_translation_m'), '.3f')} m / "
                     f"{_num(record.get('val/rpe_rotation_deg'), '.3f')} deg")
    if detail:
        parts.append(f"lr {_num(record.get('lr'), '.3g')}")
        if "epoch_seconds" in record:
            parts.append(f"{_num(record['epoch_seconds'], '.1f')} s")
    return f"{head}: " + ", ".join(parts)
