"""Declaring a typed config setting once: its default, help, allowed values and range.

A section is a dataclass whose fields are made with `setting`; the file loader, the ``--set`` checks and the
command-line options all read what a field declares here, so a default or a range has one home.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Mapping
from functools import lru_cache
from typing import Any

from admbench.errors import ConfigError

#: A model size is at most this (the paper's widest layer is 1024).
MODEL_INT_MAX = 8192
#: Integer bounds where a setting declares none.
DEFAULT_INT_RANGE = (0, 2**31 - 1)
#: Every float setting is finite and at most this in size (a typo such as 1e30 is refused, not trained).
FLOAT_ABS_MAX = 1e6


def setting(default: Any, help: str, *, choices: tuple | None = None, low: float | None = None,
            high: float | None = None, may_be_empty: bool = False, string_ok: bool = False) -> Any:
    """A dataclass field with its documentation and limits (``low``/``high``: integer range, inclusive).

    ``may_be_empty``: an empty list is meaningful (no degradation); ``string_ok``: a list setting that also
    takes one name (a sensor set such as LIO)."""
    meta = {"help": help, "choices": choices, "low": low, "high": high, "may_be_empty": may_be_empty,
            "string_ok": string_ok}
    if isinstance(default, (list, dict)):
        return dataclasses.field(default_factory=lambda: type(default)(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def fields_of(cls: type) -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(cls)}


def default_of(cls: type, name: str) -> Any:
    """A field's default (lists as lists, tuples as lists: the form a YAML file holds)."""
    f = fields_of(cls)[name]
    value = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
    return list(value) if isinstance(value, tuple) else value


def help_of(cls: type, name: str) -> str:
    return fields_of(cls)[name].metadata.get("help", "")


def section_defaults(cls: type) -> dict[str, Any]:
    """Every key of a section with its default, in declaration order (nested sections as mappings)."""
    out = {}
    for name in fields_of(cls):
        kind = kind_of(cls, name)
        out[name] = section_defaults(kind.section) if kind.section else default_of(cls, name)
    return out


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


@dataclasses.dataclass(frozen=True)
class Kind:
    """What a field's annotation admits: a scalar type, a list of one, or a nested section; maybe null."""

    scalar: type | None = None
    item: type | None = None
    section: type | None = None
    nullable: bool = False


@lru_cache(maxsize=None)
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def kind_of(cls: type, name: str) -> Kind:
    hint = _hints(cls)[name]
    args = typing.get_args(hint)
    nullable = type(None) in args
    if nullable:
        hint = next(a for a in args if a is not type(None))
        args = typing.get_args(hint)
    origin = typing.get_origin(hint)
    if origin in (list, tuple):
        return Kind(item=args[0], nullable=nullable)
    if dataclasses.is_dataclass(hint):
        return Kind(section=hint, nullable=nullable)
    return Kind(scalar=hint, nullable=nullable)


def lookup(cls: type, key: str) -> tuple[type, str] | None:
    """(section class, field name) of a dotted key below ``cls`` (``augment.imu_noise``), or None."""
    parts = key.split(".")
    for part in parts[:-1]:
        if part not in fields_of(cls) or not kind_of(cls, part).section:
            return None
        cls = kind_of(cls, part).section
    return (cls, parts[-1]) if parts[-1] in fields_of(cls) else None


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
