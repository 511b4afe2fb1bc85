"""Checking config values against what their fields declare: unknown keys, types, ranges, allowed values.

A YAML typo such as ``d_model: 1e3`` (a float), ``lr: fast`` (a string) or ``batch_size: 10**9`` would
otherwise surface deep inside torch as a TypeError or an allocation that never finishes; here it is one
`ConfigError` naming the file (or the ``--set`` override) and the key.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, ClassVar

from admbench.config.fields import Kind, fields_of, kind_of
from admbench.errors import ConfigError

#: Integer bounds where a setting declares none.
DEFAULT_INT_RANGE = (0, 2**31 - 1)
#: Every float setting is finite and at most this in size (a typo such as 1e30 is refused, not trained).
FLOAT_ABS_MAX = 1e6


def refuse_unknown(cls: type, section: str, data: Any, *, source: str = "") -> None:
    """A ConfigError naming every key of ``data`` that ``cls`` does not declare."""
    where = f"{source}: " if source else ""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}{section}: must be a section (mapping), got {type(data).__name__}")
    known = fields_of(cls)
    unknown = sorted(str(k) for k in set(data) - set(known))
    if unknown:
        raise ConfigError(f"{where}{section}: unknown key(s) {', '.join(f'{section}.{k}' for k in unknown)} "
                          f"(known: {', '.join(sorted(known))})")
    for name, value in data.items():
        kind = kind_of(cls, name)
        if kind.section and isinstance(value, Mapping):
            refuse_unknown(kind.section, f"{section}.{name}", value, source=source)


def section_from_mapping(cls: type, section: str, data: Any) -> Any:
    """A typed section from its mapping; unknown keys are refused by name, values checked by the section."""
    refuse_unknown(cls, section, data)
    return cls(**dict(data))


class MappingSection:
    """``from_dict`` / ``to_dict`` of a section stored under the config key ``SECTION`` (set by each section).

    Building from a mapping refuses unknown keys by name (a typo would otherwise change an ablation
    silently); an instance passes through; None is the section's defaults.
    """

    SECTION: ClassVar[str]

    @classmethod
    def from_dict(cls, data: Any):
        if isinstance(data, cls):
            return data
        return section_from_mapping(cls, cls.SECTION, {} if data is None else data)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def int_range(cls: type, name: str) -> tuple[int, int]:
    """The inclusive bounds of an integer field (of each entry of an integer list)."""
    meta = fields_of(cls)[name].metadata
    low, high = meta.get("low"), meta.get("high")
    return (DEFAULT_INT_RANGE[0] if low is None else low, DEFAULT_INT_RANGE[1] if high is None else high)


def coerce_floats(cls: type, data: Any) -> Any:
    """PyYAML reads ``1e-3`` (no dot) as a string: where a field is a float, such text becomes the float."""
    if not isinstance(data, Mapping):
        return data
    out = dict(data)
    for name, value in data.items():
        if name not in fields_of(cls):
            continue
        kind = kind_of(cls, name)
        if kind.section:
            out[name] = coerce_floats(kind.section, value)
        else:
            out[name] = coerce_value(kind, value)
    return out


def coerce_value(kind: Kind, value: Any) -> Any:
    if kind.scalar is float and isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def problem(cls: type, name: str, key: str, value: Any) -> str | None:
    """What is wrong with ``value`` for field ``name`` of ``cls`` (dotted ``key``), or None when fine."""
    kind, meta = kind_of(cls, name), fields_of(cls)[name].metadata
    if kind.section:
        if not isinstance(value, Mapping):
            return f"must be a section (mapping), got {type(value).__name__}"
        for sub, val in value.items():
            if sub in fields_of(kind.section):
                found = problem(kind.section, sub, f"{key}.{sub}", val)
                if found:
                    return found if found.startswith(f"{key}.{sub}") else f"{key}.{sub} {found}"
        return None
    if value is None and kind.nullable:
        return None
    if kind.item is not None:
        if meta.get("string_ok") and isinstance(value, str):
            return None
        if isinstance(value, list) and not value and meta.get("may_be_empty"):
            return None
        if not isinstance(value, list) or not value:
            return f"must be a non-empty list, got {value!r:.60}"
        for item in value:
            found = _scalar_problem(kind.item, cls, name, key, item)
            if found:
                return f"entries {found}"
        return None
    return _scalar_problem(kind.scalar, cls, name, key, value)


def _scalar_problem(scalar: type, cls: type, name: str, key: str, value: Any) -> str | None:
    if scalar is bool:
        return None if isinstance(value, bool) else f"must be true or false, got {value!r:.60}"
    if scalar is int:
        if isinstance(value, bool) or not isinstance(value, int):
            return f"must be an integer, got {value!r:.60}"
        low, high = int_range(cls, name)
        return None if low <= value <= high else f"must be between {low} and {high}, got {value!r:.60}"
    if scalar is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"must be a number, got {value!r:.60}"
        in_range = abs(value) <= FLOAT_ABS_MAX  # compared before any float conversion: huge ints overflow floats
        return None if in_range and math.isfinite(value) else \
            f"must be a finite number of at most {FLOAT_ABS_MAX:g} in size, got {value!r:.60}"
    if scalar is str:
        return None if isinstance(value, str) else f"must be a string, got {value!r:.60}"
    return None


def check_choices(obj: Any, prefix: str) -> None:
    """Every field of ``obj`` that declares ``choices`` holds one of them (a ConfigError naming the key)."""
    for f in dataclasses.fields(obj):
        allowed = f.metadata.get("choices")
        if allowed and getattr(obj, f.name) not in allowed:
            raise ConfigError(f"{prefix}.{f.name}: {getattr(obj, f.name)!r} is not one of {', '.join(allowed)}")
