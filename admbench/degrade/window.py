"""Sensor faults on a window: training's augmentation and ``predict --degrade`` (a sensor still fed, but bad;
unlike dropout, which masks it).

A fault is written ``SENSOR=KIND[:LEVEL]`` (e.g. ``rgb=noise:60``, ``lidar=range:12``; `admbench.degrade.grammar`)
and acts on a window's raw store arrays before normalisation, so the model sees what a bad sensor would give it:

  rgb    dark:F (intensity x F, 0.15)   noise:S (Gaussian, S in 0..255 units, 60)
         freeze (every frame = the first: a stuck driver)   black (all zero)
  lidar  range:M (returns beyond M metres vanish, 10)   dropout:P (pixel fraction P lost, 0.5)
         noise:S (S metres on the vertex image, 0.3)
  imu    noise:S (white noise, S in the sensor's units, 0.5)   bias:B (constant offset on all axes, 0.3)
  radar  clutter:P (fraction P of BEV cells lit with random returns, 0.2)

Each kind is one operation ``(x, level, rng) -> x`` of the sensor's module (`OPERATIONS`), drawing from the
window's generator. Training draws one per window with a probability (``data.augment.degrade`` /
``degrade_prob``), seeded per (seed, epoch, window); prediction applies one to whole sequences or frame spans
(``predict --degrade``). Which windows were degraded is returned with each window so it can be recorded.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from admbench.degrade import camera, imu, lidar, radar
from admbench.degrade.grammar import format_degradation, parse_degradation, refuse_repeated_sensors
from admbench.errors import ConfigError

#: (raw window, frames or steps first, float32; level or None; the window's generator) -> degraded window
WindowOp = Callable[[np.ndarray, "float | None", np.random.Generator], np.ndarray]

#: sensor -> kind -> operation: every kind of `admbench.degrade.grammar.KINDS`
OPERATIONS: dict[str, dict[str, WindowOp]] = {
    "rgb": {"dark": camera.dark, "noise": camera.noise, "freeze": camera.freeze, "black": camera.black},
    "lidar": {"range": lidar.range_limit, "dropout": lidar.pixel_dropout, "noise": lidar.vertex_noise},
    "imu": {"noise": imu.noise_all_axes, "bias": imu.bias_all_axes},
    "radar": {"clutter": radar.clutter},
}


@dataclass(frozen=True)
class Degradation:
    """One fault of one sensor on a window (``SENSOR=KIND[:LEVEL]``)."""

    sensor: str
    kind: str
    level: float | None = None

    @classmethod
    def parse(cls, text: str) -> Degradation:
        """``rgb=noise:60`` -> Degradation('rgb', 'noise', 60.0); a bad spec is a ConfigError saying why."""
        return cls(*parse_degradation(text))

    def __str__(self) -> str:
        return format_degradation(self.sensor, self.kind, self.level)

    @property
    def operation(self) -> WindowOp:
        return OPERATIONS[self.sensor][self.kind]

    def apply(self, raw: np.ndarray, rng: np.random.Generator, frames: np.ndarray | None = None) -> np.ndarray:
        """The sensor's raw window (frames or steps first) degraded; ``frames`` (bool per entry) limits it."""
        out = self.operation(np.asarray(raw, dtype=np.float32), self.level, rng)
        if frames is None:
            return out
        sel = np.asarray(frames, bool).reshape((-1,) + (1,) * (raw.ndim - 1))
        return np.where(sel, out, raw).astype(np.float32)


def parse_all(specs) -> list[Degradation]:
    """A list of specs (or one string) -> Degradations; one sensor may appear only once."""
    if specs is None:
        return []
    items = [specs] if isinstance(specs, str) else list(specs)
    out = [d if isinstance(d, Degradation) else Degradation.parse(d) for d in items]
    refuse_repeated_sensors(d.sensor for d in out)
    return out


def spans_mask(n_frames: int, spans) -> np.ndarray:
    """Bool per frame: True inside any of the half-open ``(start, stop)`` frame spans."""
    mask = np.zeros(n_frames, bool)
    for start, stop in spans:
        mask[max(0, int(start)):max(0, min(n_frames, int(stop)))] = True
    return mask


def alternating_spans(n_frames: int, span: int, offset: int | None = None) -> list[tuple[int, int]]:
    """Every other span of ``span`` frames, starting after the first clean one: clean, bad, clean, bad, ..."""
    start = span if offset is None else int(offset)
    return [(s, min(s + span, n_frames)) for s in range(start, n_frames, 2 * span)]


def for_prediction(data, specs, span: int | None = None) -> tuple[list, dict]:
    """Degradations for predicting ``data`` (a WindowDataset): on every frame, or with ``span`` on every other
    span of that many frames. Returns the dataset's ``test_degradations`` entry and its record (metadata)."""
    degradations = parse_all(specs)
    for d in degradations:
        if d.sensor not in data.sensors:
            raise ConfigError(f"degradation {d}: the model has no {d.sensor} sensor (it has {', '.join(data.sensors)})")
    masks, record = None, {"degradations": [str(d) for d in degradations], "frames": "all"}
    if span is not None and degradations:
        if int(span) < 1:
            raise ConfigError(f"degradation span must be at least 1 frame, got {span}")
        masks, record["frames"] = {}, {}
        for si, name in data.sequence_names:
            n = len(data.store(si)[name])
            spans = alternating_spans(n, int(span))
            masks[name] = spans_mask(n, spans)
            record["frames"][name] = [list(s) for s in spans]
    return [(d, masks) for d in degradations], record
