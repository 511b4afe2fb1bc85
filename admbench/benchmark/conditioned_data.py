"""The learned model's input under a condition: a `WindowDataset` whose raw arrays pass through the condition.

The dataset of `admbench.windows.from_config.make_dataset` (the one `admbench predict` uses, with the checkpoint's
normalisation statistics) is wrapped, not rebuilt: `_apply_degradations` (the hook prediction's own
``--degrade`` goes through, before normalisation) also applies the condition, frame by frame with
frame-keyed seeds; `load` then masks the frames a condition leaves without data, as the dataset masks an
invalid sensor frame (input zero, step invalid).
"""

from __future__ import annotations

import numpy as np
import torch

from admbench.degrade import conditions
from admbench.degrade.context import SequenceContext, context_of
from admbench.store.schema import FRAME_STREAMS
from admbench.windows.dataset import WindowDataset


class ConditionedDataset(WindowDataset):
    """A `WindowDataset` seen through one condition at one severity."""

    condition: str
    severity: str
    condition_seed: int

    @classmethod
    def wrap(cls, data: WindowDataset, condition: str, severity: str, seed: int) -> ConditionedDataset:
        """``data`` (its stores, statistics, windows) under ``condition``; ``data`` itself is left as it is."""
        obj = cls.__new__(cls)
        obj.__dict__.update(data.__dict__)
        obj.condition, obj.severity, obj.condition_seed = condition, severity, int(seed)
        obj._contexts, obj._masks, obj._current = {}, {}, 0
        return obj

    def context(self, store_index: int, sequence: str) -> SequenceContext:
        key = (store_index, sequence)
        if key not in self._contexts:
            store = self.store(store_index)
            params = (store.attrs.get("params") or {}).get("lidar") or {}
            self._contexts[key] = context_of(store[sequence], self.condition_seed, params)
        return self._contexts[key]

    def masks(self, store_index: int, sequence: str) -> dict[str, np.ndarray]:
        """Sensor -> bool per frame without data under the condition (only sensors it masks)."""
        key = (store_index, sequence)
        if key not in self._masks:
            ctx = self.context(store_index, sequence)
            found = {s: conditions.masked_frames(self.condition, self.severity, s, ctx) for s in self.sensors}
            self._masks[key] = {s: m for s, m in found.items() if m is not None}
        return self._masks[key]

    def load(self, store_index: int, sequence: str, start: int, steps: int, rng=None):
        self._current = store_index
        item = super().load(store_index, sequence, start, steps, rng=rng)
        stop = start + steps + 1
        for sensor, bad in self.masks(store_index, sequence).items():
            if sensor in FRAME_STREAMS:
                gone = bad[start:stop]
                lost_steps = gone[:-1] | gone[1:]            # a step needs both of its frames
            else:
                gone = lost_steps = bad[start + 1:stop]
            item["inputs"][sensor][torch.from_numpy(gone)] = 0.0
            item["valid"][sensor] = item["valid"][sensor] & ~torch.from_numpy(np.ascontiguousarray(lost_steps))
        return item

    def _apply_degradations(self, sensor, raw, sequence, start, stop, drawn, rng):
        raw = super()._apply_degradations(sensor, raw, sequence, start, stop, drawn, rng)
        first = start if sensor in FRAME_STREAMS else start + 1
        ctx = self.context(self._current, sequence)
        return conditions.apply(self.condition, self.severity, sensor, raw, np.arange(first, stop), ctx)
