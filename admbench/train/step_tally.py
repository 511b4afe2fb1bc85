"""An epoch's loss terms, router weights and finiteness check, kept on the device between logging reads.

Each `float(loss)` or `if torch.isfinite(loss)` makes the host wait for the GPU to finish the step. Here every
per-step number stays a device tensor: the losses waiting for their finiteness check are read in one transfer
every `every` steps (which is also when the progress bar learns the loss), and the sums once, when the epoch
ends. The sums are the ones a host loop would make: the loss terms in float64 (what adding Python floats of
float32 values does), the router weights in their own dtype, in step order, so the logged means are bit-identical.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import torch


@dataclass(frozen=True)
class NonFinite:
    """The first step of a read whose loss was not finite (``step``: steps completed before it)."""

    step: int
    value: float


class StepTally:
    """Sums of an epoch's loss terms and router weights, and the losses not yet checked, all on the device."""

    def __init__(self, every: int, sensors: list[str]):
        self.every, self.sensors = max(1, int(every)), sensors
        self.terms: dict[str, torch.Tensor] = {}
        self.router: dict[str, torch.Tensor] = {}
        self._pending: list[tuple[int, torch.Tensor]] = []

    def add(self, step: int, losses: dict[str, torch.Tensor], out: dict[str, Any]) -> None:
        """Record one step (``step`` = steps completed before it); queues no host read."""
        for k, v in losses.items():
            self.terms[k] = self.terms.get(k, 0.0) + v.detach().double()  # 0.0 + x: always a fresh tensor
        add_router_weights(self.router, out, self.sensors)
        self._pending.append((step, losses["total"].detach().reshape(-1)[:1]))

    def due(self) -> bool:
        """Whether a logging interval's worth of steps waits to be read."""
        return len(self._pending) >= self.every

    def read(self) -> tuple[float | None, NonFinite | None]:
        """(last loss, first non-finite step or None) of the steps since the last read: one device->host copy."""
        if not self._pending:
            return None, None
        steps = [s for s, _ in self._pending]
        values = torch.cat([v for _, v in self._pending]).tolist()
        self._pending = []
        bad = next((NonFinite(s, v) for s, v in zip(steps, values) if not math.isfinite(v)), None)
        return values[-1], bad

    def means(self, n: int) -> tuple[dict[str, float], dict[str, float]]:
        """(loss term means, router weight means) over ``n`` steps, read to the host once per number."""
        return ({k: float(v) / n for k, v in self.terms.items()},
                {k: float(v) / n for k, v in self.router.items()})


def add_router_weights(acc: dict[str, torch.Tensor], out: dict[str, Any], sensors: list[str]) -> None:
    """Accumulate the mean router weight per branch and sensor (kept on the device until the epoch ends)."""
    for branch, w in (out.get("weights") or {}).items():
        if not isinstance(w, torch.Tensor) or w.shape[-1] != len(sensors):
            continue
        mean = w.detach().reshape(-1, len(sensors)).mean(dim=0)
        for s, sensor in enumerate(sensors):
            key = f"router/{branch}/{sensor}"
            acc[key] = acc.get(key, 0.0) + mean[s]
