"""The ``SENSOR=KIND[:LEVEL]`` grammar of sensor faults (``data.augment.degrade``, ``predict --degrade``).

The one place that names the faults a window takes and their default levels (`KINDS`), so a config file is
checked where it is read; this module imports nothing above the ground floor (`admbench.config` reads it).
What each kind does is `admbench.degrade.window` (its operations in `camera`, `lidar`, `imu`, `radar`); the
benchmark's conditions name their faults in the same ``SENSOR=KIND`` spelling (`admbench.degrade.conditions`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from admbench.errors import ConfigError

#: sensor -> kind -> default level (None: the kind takes no level)
KINDS: dict[str, dict[str, float | None]] = {
    "rgb": {"dark": 0.15, "noise": 60.0, "freeze": None, "black": None},
    "lidar": {"range": 10.0, "dropout": 0.5, "noise": 0.3},
    "imu": {"noise": 0.5, "bias": 0.3},
    "radar": {"clutter": 0.2},
}

#: other spellings of a sensor -> the store's name for it (the benchmark's conditions say "camera")
SENSOR_SPELLINGS: dict[str, str] = {"camera": "rgb"}


def sensor_name(text: str) -> str:
    """The store's name of a sensor as written (``camera`` -> ``rgb``); unknown names are returned as given."""
    text = str(text).strip()
    return SENSOR_SPELLINGS.get(text, text)


def split_fault(text: Any) -> tuple[str, str, str] | None:
    """``SENSOR=KIND[:LEVEL]`` -> (sensor, kind, level text) with the sensor's store name; None without ``=``."""
    sensor, sep, rest = str(text).partition("=")
    if not sep:
        return None
    kind, _, level_text = rest.strip().partition(":")
    return sensor_name(sensor), kind.strip(), level_text.strip()


def parse_degradation(text: Any) -> tuple[str, str, float | None]:
    """``rgb=noise:60`` -> ('rgb', 'noise', 60.0); a bad spec is a ConfigError saying why."""
    parts = split_fault(text)
    if parts is None or not parts[1]:
        raise ConfigError(f"degradation {text!r}: expected SENSOR=KIND[:LEVEL], e.g. rgb=noise:60")
    sensor, kind, level_text = parts
    if sensor not in KINDS:
        raise ConfigError(f"degradation {text!r}: unknown sensor {sensor!r}; known: {', '.join(KINDS)}")
    if kind not in KINDS[sensor]:
        raise ConfigError(f"degradation {text!r}: unknown kind {kind!r} for {sensor}; "
                          f"known: {', '.join(KINDS[sensor])}")
    default = KINDS[sensor][kind]
    if not level_text:
        return sensor, kind, default
    if default is None:
        raise ConfigError(f"degradation {text!r}: {sensor}={kind} takes no level")
    try:
        level = float(level_text)
    except ValueError:
        raise ConfigError(f"degradation {text!r}: level {level_text!r} is not a number") from None
    if not math.isfinite(level) or level < 0:
        raise ConfigError(f"degradation {text!r}: level must be a finite number >= 0")
    return sensor, kind, level


def format_degradation(sensor: str, kind: str, level: float | None) -> str:
    return f"{sensor}={kind}" + ("" if level is None else f":{level:g}")


def refuse_repeated_sensors(sensors: Iterable[str]) -> None:
    seen = list(sensors)
    dup = sorted({s for s in seen if seen.count(s) > 1})
    if dup:
        raise ConfigError(f"degradations: sensor(s) {', '.join(dup)} given more than once")


def normalise_degradations(specs: Any) -> tuple[str, ...]:
    """A list of specs (or one string) in their canonical spelling; one sensor may appear only once."""
    if specs is None:
        return ()
    items = [specs] if isinstance(specs, str) else list(specs)
    parsed = [parse_degradation(item) for item in items]
    refuse_repeated_sensors(p[0] for p in parsed)
    return tuple(format_degradation(*p) for p in parsed)
