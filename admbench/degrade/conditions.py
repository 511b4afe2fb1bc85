"""The benchmark's conditions: one registry entry each (name, sensors it changes, level per severity, operation).

A condition is a sensor fault at three severities, its draws keyed by (seed, condition, sequence, frame) so
that every method sees the same data. Each names its fault per sensor in the ``SENSOR=KIND`` spelling of
`admbench.degrade.grammar` (``kinds``: ``camera-dark`` is ``rgb=dark``, the operation training's ``rgb=dark``
uses too; ``imu-bias`` is ``imu=bias_direction``, not training's all-axes ``imu=bias``); ``--conditions`` takes
either spelling (`canonical`). The operations live in the sensor modules (`camera`, `lidar`, `imu`).

To add a condition, add one `register(Condition(...))` below (or in your own module imported here): give the
sensors it changes, its three levels, per sensor the kind of fault (a name no other condition uses), and per
sensor an operation ``(raw, frames, level, ctx, name) -> raw`` on the store's raw arrays (frames first;
``frames`` are the sequence's frame or step indices), or a ``masked`` function that marks frames invalid
(masked by the model, skipped by KISS-ICP). Nothing else needs to change: the runner, KISS-ICP and the learned
model all apply conditions through `apply` / `masked_frames`.

A scene condition (``scene=True``, e.g. ``tunnel``) is another world, not an operation on stored frames: the
same sequences driven through it, in a second store the user names (``--scene tunnel=STORE``); every sensor
sees it, it has one level (severity ``-``, like clean), and it is run only when its store is given.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from admbench.degrade import camera, imu, lidar
from admbench.degrade.context import SequenceContext
from admbench.degrade.grammar import KINDS, split_fault
from admbench.errors import ConfigError
from admbench.sensor_sets import SENSORS

SEVERITIES = ("light", "moderate", "heavy")
CLEAN = "clean"

#: (raw, frames, level, context, condition name) -> raw; frames first, in the store's units
Operation = Callable[[np.ndarray, np.ndarray, Any, SequenceContext, str], np.ndarray]
#: (n_frames, level, context, condition name) -> bool per frame (True = no data)
MaskRule = Callable[[int, Any, SequenceContext, str], np.ndarray]


@dataclass(frozen=True)
class Condition:
    """One degradation: what it does, on which sensors, and its level at each severity."""

    name: str
    description: str
    levels: dict[str, Any]                      #: severity -> level (a number or a tuple)
    unit: str
    operations: dict[str, Operation] = field(default_factory=dict)
    masked: dict[str, MaskRule] = field(default_factory=dict)
    kinds: dict[str, str] = field(default_factory=dict)  #: sensor -> its fault's KIND (``SENSOR=KIND``)
    acts_on: str = ""                           #: "points", "image", "samples" (for the docs and table)
    version: int = 1                            #: bump when the operation changes: finished cells are redone
    scene: bool = False                         #: another world: read from the store given for it, one level
    #: whether the operation draws anything (noise, dropped points, an outage's placement): a condition that draws
    #: nothing (fog, darkening, blur, a clock offset) is the same under every condition seed, so it is run once
    #: (seed 0), and its ± is over training seeds only instead of repeating one value per condition seed
    draws: bool = True

    @property
    def sensors(self) -> tuple[str, ...]:
        """Sensors whose data this condition changes (a scene: all of them)."""
        return SENSORS if self.scene else tuple(dict.fromkeys([*self.operations, *self.masked]))

    def level(self, severity: str) -> Any:
        return None if self.name == CLEAN or self.scene else self.levels[severity]


CONDITIONS: dict[str, Condition] = {}
#: (sensor, kind) -> the condition that applies that fault
FAULTS: dict[tuple[str, str], str] = {}


def register(condition: Condition) -> Condition:
    """Add a condition to the registry (names are unique; every severity needs a level, every sensor a kind of
    fault that no other condition applies)."""
    if condition.name in CONDITIONS:
        raise ValueError(f"condition {condition.name!r} registered twice")
    if condition.name != CLEAN and not condition.scene and set(condition.levels) != set(SEVERITIES):
        raise ValueError(f"condition {condition.name!r}: levels for {', '.join(SEVERITIES)} needed")
    if condition.name != CLEAN and not condition.scene and set(condition.kinds) != set(condition.sensors):
        raise ValueError(f"condition {condition.name!r}: a kind of fault for each of {', '.join(condition.sensors)}"
                         " needed")
    for sensor, kind in condition.kinds.items():
        if (sensor, kind) in FAULTS:
            raise ValueError(f"condition {condition.name!r}: {sensor}={kind} is already {FAULTS[sensor, kind]!r}")
    CONDITIONS[condition.name] = condition
    FAULTS.update({(sensor, kind): condition.name for sensor, kind in condition.kinds.items()})
    return condition


def _lidar(op: lidar.VertexOp) -> Operation:
    """A point operation on vertex images as a condition's operation: each frame degraded, normals recomputed."""
    def apply(raw, frames, level, ctx, name):
        return lidar.degrade_lidar_frames(op, raw, frames, level, ctx, name)
    return apply


def _every_frame(op) -> Operation:
    """A window operation that draws nothing as a condition's operation (the same on every frame)."""
    def apply(raw, frames, level, ctx, name):
        return op(raw, level, None)
    return apply


register(Condition(CLEAN, "no degradation: the store's data as it is", {}, ""))
register(Condition("lidar-range", "fog: LiDAR returns beyond a range vanish", {"light": 30.0, "moderate": 20.0,
                   "heavy": 10.0}, "m", {"lidar": _lidar(lidar.range_cut)}, acts_on="points",
                   kinds={"lidar": "fog"}, draws=False))
register(Condition("lidar-dropout", "LiDAR points lost at random, anew each frame",
                   {"light": 0.3, "moderate": 0.6, "heavy": 0.9}, "fraction",
                   {"lidar": _lidar(lidar.point_dropout)}, acts_on="points",
                   kinds={"lidar": "point_dropout"}))
register(Condition("lidar-beams", "LiDAR beam loss: whole rings (image rows) missing, the same all sequence",
                   {"light": 0.25, "moderate": 0.5, "heavy": 0.75}, "fraction of rings",
                   {"lidar": _lidar(lidar.beam_loss)}, acts_on="points",
                   kinds={"lidar": "beams"}))
register(Condition("lidar-noise", "LiDAR range noise (Gaussian along each ray)",
                   {"light": 0.05, "moderate": 0.15, "heavy": 0.4}, "m (σ)",
                   {"lidar": _lidar(lidar.range_noise)}, acts_on="points",
                   kinds={"lidar": "range_noise"}))
register(Condition("lidar-outage", "LiDAR outage: one contiguous span of frames has no scan (invalid, masked)",
                   {"light": 0.1, "moderate": 0.25, "heavy": 0.5}, "fraction of frames",
                   masked={"lidar": lambda n, level, ctx, name: lidar.outage_span(n, level, ctx, name)},
                   acts_on="frames", kinds={"lidar": "outage"}))
register(Condition("camera-dark", "camera under-exposed: intensities scaled down",
                   {"light": 0.5, "moderate": 0.25, "heavy": 0.1}, "intensity factor",
                   {"rgb": _every_frame(camera.dark)}, acts_on="image",
                   kinds={"rgb": "dark"}, draws=False))
register(Condition("camera-black", "camera frames delivered black at random (fed as black, not masked)",
                   {"light": 0.25, "moderate": 0.5, "heavy": 1.0}, "fraction of frames",
                   {"rgb": camera.black_frames}, acts_on="image",
                   kinds={"rgb": "black_frames"}))
register(Condition("camera-missing", "camera frames missing at random (no image: invalid, masked)",
                   {"light": 0.25, "moderate": 0.5, "heavy": 1.0}, "fraction of frames",
                   masked={"rgb": camera.missing_frames}, acts_on="frames",
                   kinds={"rgb": "missing"}))
register(Condition("camera-blur", "horizontal motion blur (box kernel along rows)",
                   {"light": 0.02, "moderate": 0.05, "heavy": 0.1}, "kernel / image width",
                   {"rgb": camera.motion_blur}, acts_on="image",
                   kinds={"rgb": "blur"}, draws=False))
register(Condition("imu-noise", "IMU white noise (gyro rad/s, accelerometer m/s²)",
                   {"light": (0.01, 0.1), "moderate": (0.03, 0.3), "heavy": (0.1, 1.0)}, "σ (rad/s, m/s²)",
                   {"imu": imu.white_noise}, acts_on="samples",
                   kinds={"imu": "white_noise"}))
register(Condition("imu-bias", "IMU constant bias, random direction per sequence (gyro rad/s, accel m/s²)",
                   {"light": (0.005, 0.05), "moderate": (0.02, 0.2), "heavy": (0.05, 0.5)}, "norm (rad/s, m/s²)",
                   {"imu": imu.bias_direction}, acts_on="samples",
                   kinds={"imu": "bias_direction"}))
register(Condition("spatial-misalign", "extrinsic error: LiDAR and IMU each rotated off the camera/body frame "
                   "about a random axis (each LiDAR point in its own pixel)", {"light": 1.0, "moderate": 2.0,
                   "heavy": 3.0}, "deg", {"lidar": _lidar(lidar.misaligned), "imu": imu.misaligned},
                   acts_on="points, samples", version=2, kinds={"lidar": "misalign", "imu": "misalign"}))
register(Condition("temporal-misalign", "IMU clock offset: each window holds the samples taken this much later",
                   {"light": 0.010, "moderate": 0.025, "heavy": 0.050}, "s", {"imu": imu.clock_offset},
                   acts_on="samples", kinds={"imu": "clock_offset"}, draws=False))

register(Condition("tunnel", "the same drives through a tunnel: smooth walls and a ceiling only, degenerate along "
                   "the road for scan matching (`admbench synth kitti --scene tunnel`; its store via --scene "
                   "tunnel=STORE)", {}, "", acts_on="world", scene=True))


def seeds_of(name: str, severity: str, condition_seeds) -> list[int]:
    """The condition seeds a (condition, severity) is run at: all of them where the condition draws, else seed 0
    (clean and a scene draw nothing either)."""
    cond = CONDITIONS.get(name)
    if severity == "-" or (cond is not None and not cond.draws):
        return [0]
    return [int(s) for s in condition_seeds]


def severities_of(name: str, severities: list[str]) -> list[str]:
    """The severities a condition is run at: clean and scenes have one level ("-"), the others those asked for."""
    cond = CONDITIONS.get(name)
    return ["-"] if name == CLEAN or (cond is not None and cond.scene) else list(severities)


def parse_scenes(items: list[str] | None) -> dict[str, str]:
    """``--scene NAME=STORE`` (repeatable) -> {scene condition: store path}; names must be scene conditions."""
    scenes: dict[str, str] = {}
    for item in items or []:
        name, sep, path = item.partition("=")
        name = name.strip()
        known = [c.name for c in CONDITIONS.values() if c.scene]
        if not sep or not path.strip():
            raise ConfigError(f"--scene expects NAME=STORE, e.g. tunnel=tunnel_test.zarr; got {item!r}")
        if name not in known:
            raise ConfigError(f"--scene {name!r}: not a scene condition; known: {', '.join(known)}")
        if name in scenes:
            raise ConfigError(f"--scene {name}: given twice")
        scenes[name] = path.strip()
    return scenes


def get(name: str) -> Condition:
    if name not in CONDITIONS:
        raise ConfigError(f"--conditions: unknown condition {name!r}; known: {', '.join(CONDITIONS)}")
    return CONDITIONS[name]


def canonical(text: str) -> str:
    """A condition as named in ``--conditions``: its name (``camera-dark``) or its fault in the ``SENSOR=KIND``
    spelling (``rgb=dark``, ``camera=dark``) -> its name. Levels come from the severities, not the spelling."""
    parts = split_fault(text)
    if parts is None:
        return text
    sensor, kind, level = parts
    if level:
        raise ConfigError(f"--conditions {text!r}: a condition's levels are its severities (--severities); "
                          f"give {sensor}={kind}")
    if (sensor, kind) not in FAULTS:
        window_only = kind in KINDS.get(sensor, {})
        raise ConfigError(f"--conditions: unknown condition {text!r}" + (
            f" ({sensor}={kind} is a training / predict --degrade fault, no benchmark condition)" if window_only
            else "") + "; known: " + ", ".join(f"{n} ({c.name})" for n, c in _spellings().items()))
    return FAULTS[sensor, kind]


def _spellings() -> dict[str, Condition]:
    return {"+".join(f"{s}={k}" for s, k in c.kinds.items()): c for c in CONDITIONS.values() if c.kinds}


def parse_conditions(text: str | None, scenes: dict[str, Any] | None = None) -> list[str]:
    """``--conditions`` (comma list; default all) -> names, clean always first (every ratio needs it), then every
    scene whose store is given (``scenes``) if not listed. A scene named without its store is refused."""
    scenes = scenes or {}
    names = [canonical(n.strip()) for n in (text or "").split(",") if n.strip()] or \
        [n for n, c in CONDITIONS.items() if not c.scene]
    names += [n for n in scenes if n not in names]
    for n in names:
        if get(n).scene and n not in scenes:
            raise ConfigError(f"--conditions {n}: a scene condition reads its own store; give --scene {n}=STORE")
    if len(set(names)) != len(names):
        raise ConfigError(f"--conditions {text!r}: a condition is given twice")
    return [CLEAN] + [n for n in names if n != CLEAN]


def parse_severities(text: str | None) -> list[str]:
    """``--severities`` (comma list of light, moderate, heavy; default moderate)."""
    names = [n.strip() for n in (text or "moderate").split(",") if n.strip()]
    for n in names:
        if n not in SEVERITIES:
            raise ConfigError(f"--severities: unknown severity {n!r}; known: {', '.join(SEVERITIES)}")
    if not names or len(set(names)) != len(names):
        raise ConfigError(f"--severities {text!r}: give each of {', '.join(SEVERITIES)} at most once")
    return [s for s in SEVERITIES if s in names]


def apply(name: str, severity: str, sensor: str, raw: np.ndarray, frames: np.ndarray,
          ctx: SequenceContext) -> np.ndarray:
    """``raw`` (frames or steps ``frames`` of one sensor) under condition ``name`` at ``severity``."""
    cond = get(name)
    op = cond.operations.get(sensor)
    if op is None:
        return raw
    return op(raw, np.asarray(frames), cond.level(severity), ctx, name)


def masked_frames(name: str, severity: str, sensor: str, ctx: SequenceContext) -> np.ndarray | None:
    """Bool per frame of the sequence where ``sensor`` has no data under the condition (None: it has all)."""
    cond = get(name)
    rule = cond.masked.get(sensor)
    return None if rule is None else rule(ctx.n_frames, cond.level(severity), ctx, name)
