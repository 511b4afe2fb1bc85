"""Versioned configuration files: YAML, bundled under `admbench/configs/`, with dotted overrides.

Every config file carries ``config_version``; a file written for another version is refused
rather than half-understood, and so is a top-level section or a key admbench does not know (a typo
such as ``tranin:`` would otherwise leave the whole section at its defaults). A file holds only what
differs from the typed sections' defaults (`admbench.config.sections`); the loaded config has every key. Overrides use
``key.sub=value`` with YAML-typed values, so the command line and the file speak the same
language. Files and values are read by `admbench.yaml_io.load_yaml` (anchors/aliases bounded).
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from admbench.atomic import write_text_atomic
from admbench.config.sections import (
    CONFIG_VERSION,
    KNOWN_SECTIONS,
    Sections,
    check_config_types,
    check_override_type,
    resolve_defaults,
)
from admbench.errors import ConfigError
from admbench.yaml_io import load_yaml


def bundled_configs() -> list[str]:
    """Names of the configuration files shipped with admbench (without .yaml)."""
    root = resources.files("admbench") / "configs"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def load_config(name_or_path: str | Path, overrides: Iterable[str] = ()) -> dict[str, Any]:
    """Load a bundled config by name (e.g. ``tiny``) or a YAML file by path, then apply overrides."""
    path = Path(name_or_path)
    if path.suffix in {".yaml", ".yml"} or path.exists():
        if not path.is_file():
            raise ConfigError(f"{path}: config file not found")
        source = str(path)
        try:
            text = path.read_bytes().decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ConfigError(f"{source}: not UTF-8 text (byte {exc.start})") from None
    else:
        res = resources.files("admbench") / "configs" / f"{name_or_path}.yaml"
        if not res.is_file():
            raise ConfigError(f"unknown config {name_or_path!r}; bundled: {', '.join(bundled_configs())}")
        text = res.read_text()
        source = f"admbench/configs/{name_or_path}.yaml"
    cfg = load_yaml(text, source) or {}  # one loader: safe types, anchors/aliases bounded
    if not isinstance(cfg, dict):
        raise ConfigError(f"{source}: top level must be a mapping")
    version = cfg.get("config_version")
    if version != CONFIG_VERSION:
        raise ConfigError(f"{source}: config_version is {version!r}, this admbench reads {CONFIG_VERSION}")
    unknown = [str(k) for k in cfg if k not in KNOWN_SECTIONS]
    if unknown:
        raise ConfigError(f"{source}: unknown section(s) {', '.join(repr(k) for k in unknown)} "
                          f"(known: {', '.join(KNOWN_SECTIONS)})")
    check_config_types(cfg, source)
    return apply_overrides(resolve_defaults(cfg), overrides)  # keys a file leaves out: the typed defaults


def load_sections(name_or_path: str | Path, overrides: Iterable[str] = ()) -> Sections:
    """`load_config` parsed into its typed sections: what a command hands down (parsed here, once)."""
    return Sections.from_config(load_config(name_or_path, overrides))


def apply_overrides(cfg: dict[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """Return a copy of ``cfg`` with each ``a.b.c=value`` applied; unknown keys are an error (typos)."""
    out = copy.deepcopy(cfg)
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"override {item!r} is not of the form key.sub=value")
        key, raw = item.split("=", 1)
        parts = key.strip().split(".")
        node = out
        for part in parts[:-1]:
            if not isinstance(node.get(part), dict):
                raise ConfigError(f"override {item!r}: {part!r} is not a section of the config")
            node = node[part]
        if parts[-1] not in node:
            raise ConfigError(f"override {item!r}: unknown key {key!r} (known: {', '.join(sorted(node))})")
        value = load_yaml(raw, f"override {item!r}")
        node[parts[-1]] = check_override_type(item, key.strip(), value)
    return out


def dump_config(cfg: dict[str, Any] | Sections, path: Path) -> None:
    """Write a resolved config (a mapping, or sections as `Sections.to_dict` gives them) next to a run's results
    (atomically), so the run can be reproduced."""
    if isinstance(cfg, Sections):
        cfg = cfg.to_dict()
    write_text_atomic(path, yaml.safe_dump(cfg, sort_keys=False))
