"""Declaring a typed config setting once: its default, help, allowed values and range.

A section is a dataclass whose fields are made with `setting`; the file loader, the ``--set`` checks
(`admbench.config.checks`) and the command-line options all read what a field declares here, so a default or a
range has one home.
"""

from __future__ import annotations

import dataclasses
import typing
from functools import cache
from typing import Any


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


@dataclasses.dataclass(frozen=True)
class Kind:
    """What a field's annotation admits: a scalar type, a list of one, or a nested section; maybe null."""

    scalar: type | None = None
    item: type | None = None
    section: type | None = None
    nullable: bool = False


@cache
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
