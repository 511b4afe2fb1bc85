"""The sections of a config file and their typed forms; the one place that lists them.

A config file names at most these sections; each is checked against its dataclass (unknown keys,
types, ranges) where the file is read, and every key a file leaves out takes the dataclass default,
so the bundled YAML files hold only what differs from the defaults.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from admbench.config.checks import coerce_floats, problem, refuse_unknown
from admbench.config.data import DataConfig
from admbench.config.fields import fields_of, kind_of, lookup, section_defaults
from admbench.config.model import LossConfig, ModelConfig
from admbench.config.train import TrainConfig
from admbench.errors import ConfigError

#: Version of the config file format this admbench reads and writes.
CONFIG_VERSION = 1
#: Section name -> its typed form, in the order a resolved config lists them.
SECTIONS: dict[str, type] = {"model": ModelConfig, "loss": LossConfig, "train": TrainConfig, "data": DataConfig}
#: Top-level keys of a config file; any other is refused by name.
KNOWN_SECTIONS = ("config_version", *SECTIONS)


@dataclass
class Sections:
    """A config parsed into its typed sections (once per command): what a command hands down to the leaf.

    ``record`` is the resolved mapping the sections were parsed from, with every change made through
    `with_values`; `to_dict` gives it back, so that config.yaml and a checkpoint's config hold what the file
    and the overrides said (a sensor set by its name, numbers as written), byte for byte.
    """

    model: ModelConfig
    loss: LossConfig
    train: TrainConfig
    data: DataConfig
    record: dict[str, Any] | None = dataclasses.field(default=None, repr=False, compare=False)

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any] | Sections) -> Sections:
        """The typed sections of a config mapping (sections already parsed are returned as they are)."""
        if isinstance(cfg, Sections):
            return cfg
        return cls(model=ModelConfig.from_dict(cfg.get("model") or {}),
                   loss=LossConfig.from_dict(cfg.get("loss") or {}),
                   train=TrainConfig.from_dict(cfg.get("train")), data=DataConfig.from_dict(cfg.get("data")),
                   record=copy.deepcopy(dict(cfg)))

    def to_dict(self) -> dict[str, Any]:
        """The resolved config as it is written (config.yaml, a checkpoint's config): a copy of ``record``."""
        if self.record is not None:
            return copy.deepcopy(self.record)
        return {"config_version": CONFIG_VERSION,
                **{name: _plain(dataclasses.asdict(getattr(self, name))) for name in SECTIONS}}

    def with_values(self, values: Mapping[str, Any]) -> Sections:
        """These sections with ``section.key`` -> value set, typed (checked by the section) and in the record."""
        if not values:
            return self
        record, typed = self.to_dict(), {}
        for key, value in values.items():
            section, _, name = key.partition(".")
            if section not in SECTIONS or name not in fields_of(SECTIONS[section]):
                raise ValueError(f"{key!r} is not a key of a config section")
            typed.setdefault(section, {})[name] = value
            node = record.get(section)
            if not isinstance(node, dict):
                node = record[section] = {}
            node[name] = value
        replaced = {section: dataclasses.replace(getattr(self, section), **changes)
                    for section, changes in typed.items()}
        return dataclasses.replace(self, **replaced, record=record)


def _plain(value: Any) -> Any:
    """Tuples as lists, recursively (the form a YAML file holds)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _message(key: str, found: str) -> str:
    return found if found.startswith(key) else f"{key} {found}"


def check_config_types(cfg: dict[str, Any], source: str) -> None:
    """Raise `ConfigError` naming ``source`` and the key for an unknown key or a value of a wrong type or range.

    Float-valued keys given as ``1e-3`` (a string to PyYAML) are converted in place.
    """
    for section, cls in SECTIONS.items():
        if section not in cfg:
            continue
        value = cfg[section]
        if not isinstance(value, Mapping):
            raise ConfigError(f"{source}: '{section}' must be a section (mapping), got {type(value).__name__}")
        refuse_unknown(cls, section, value, source=source)
        cfg[section] = coerce_floats(cls, value)
        for name, item in cfg[section].items():
            found = problem(cls, name, f"{section}.{name}", item)
            if found:
                raise ConfigError(f"{source}: {_message(f'{section}.{name}', found)}")


def check_override_type(item: str, key: str, value: Any) -> Any:
    """The same check for one ``--set key=value``; returns the value (``1e-3`` text as a float)."""
    section, _, rest = key.partition(".")
    found_field = lookup(SECTIONS[section], rest) if section in SECTIONS and rest else None
    if found_field is None:
        return value
    cls, name = found_field
    value = coerce_floats(cls, {name: value})[name]
    found = problem(cls, name, key, value)
    if found:
        raise ConfigError(f"override {item!r}: {_message(key, found)}")
    return value


def resolve_defaults(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The config with every section complete: the file's values over the typed defaults, nested ones too."""
    out: dict[str, Any] = {k: v for k, v in cfg.items() if k not in SECTIONS}
    for section, cls in SECTIONS.items():
        out[section] = _merge(section_defaults(cls), cfg.get(section) or {}, cls)
    return out


def _merge(defaults: dict[str, Any], given: Mapping[str, Any], cls: type) -> dict[str, Any]:
    merged = {**defaults, **given}
    for name in fields_of(cls):
        sub = defaults.get(name)
        if isinstance(sub, dict) and isinstance(given.get(name), Mapping):
            merged[name] = _merge(sub, given[name], kind_of(cls, name).section)
    return merged
