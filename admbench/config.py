"""Versioned configuration files: YAML, bundled under `admbench/configs/`, with dotted overrides.

Every config file carries ``config_version``; a file written for another version is refused
rather than half-understood. Overrides use ``key.sub=value`` with YAML-typed values, so the
command line and the file speak the same language.
"""

from __future__ import annotations

import copy
from importlib import resources
from pathlib import Path
from typing import Any, Iterable

import yaml

from admbench.config_types import check_config_types, check_override_type, yaml_problem
from admbench.errors import ConfigError

CONFIG_VERSION = 1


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
    try:
        cfg = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: not valid YAML: {yaml_problem(exc)}") from None
    if not isinstance(cfg, dict):
        raise ConfigError(f"{source}: top level must be a mapping")
    version = cfg.get("config_version")
    if version != CONFIG_VERSION:
        raise ConfigError(f"{source}: config_version is {version!r}, this admbench reads {CONFIG_VERSION}")
    check_config_types(cfg, source)
    if isinstance(cfg.get("train"), dict):  # keys a file leaves out take the typed section's defaults
        from admbench.train.config import train_defaults

        cfg["train"] = {**train_defaults(), **cfg["train"]}
    return apply_overrides(cfg, overrides)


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
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError as exc:
            raise ConfigError(f"override {item!r}: the value is not YAML ({str(exc).splitlines()[0]})") from None
        node[parts[-1]] = check_override_type(item, key.strip(), value)
    return out


def dump_config(cfg: dict[str, Any], path: Path) -> None:
    """Write a resolved config next to a run's results, so the run can be reproduced."""
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
