"""Type and range checks of configuration values, against the bundled paper config as the example.

A YAML typo such as ``d_model: 1e3`` (a float), ``lr: fast`` (a string) or ``batch_size: 10**9``
otherwise surfaces deep inside torch as a TypeError or an allocation that never finishes; here it
is one `ConfigError` naming the file (or the ``--set`` override) and the key. Keys the example does
not know are left to the sections' own checks (unknown keys are errors there).
"""

from __future__ import annotations

import math
from functools import lru_cache
from importlib import resources
from typing import Any

from admbench.errors import ConfigError
from admbench.yaml_io import load_yaml, yaml_problem  # noqa: F401 - yaml_problem: kept importable from here

#: Integer ranges: every model size is at most this (the paper's largest layer is 1024 wide).
MODEL_INT_MAX = 8192
INT_RANGES = {"train.seed": (0, 2**32 - 1), "train.num_workers": (0, 256), "train.cache_mb": (0, 10**7), "train.epochs": (0, 10**6),
              "train.window": (1, 10**4), "train.stride": (1, 10**6), "train.batch_size": (1, 65536)}
FLOAT_ABS_MAX = 1e6
#: Sections that, when given, must be mappings (missing keys take their defaults in load_config).
REQUIRED_SECTIONS = ("train",)
#: Top-level keys of a config file (those of the bundled configs); any other is refused by name.
KNOWN_SECTIONS = ("config_version", "model", "loss", "train", "data")
#: Keys that take a string as well as the example's list (a named sensor set such as LIO).
STRING_OR_LIST = {"model.sensors"}
#: List keys where an empty list is meaningful (no degradation).
MAY_BE_EMPTY = {"data.augment.degrade"}
#: Keys where null means "off" / "all" even though the example sets a value.
NULLABLE = {"train.keep_last", "train.grad_clip", "model.resnet_weights", "data.augment.lidar_max_range"}


@lru_cache(maxsize=1)
def _example() -> dict[str, Any]:
    return load_yaml((resources.files("admbench") / "configs" / "paper.yaml").read_text(),
                     "admbench/configs/paper.yaml")


def _lookup(key: str) -> tuple[bool, Any]:
    node: Any = _example()
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return False, None
        node = node[part]
    return True, node


def _coerce_floats(tree: Any, example: Any) -> Any:
    """PyYAML reads ``1e-3`` (no dot) as a string: where the example holds a float, such text becomes the float."""
    if isinstance(example, dict) and isinstance(tree, dict):
        return {k: _coerce_floats(v, example[k]) if k in example else v for k, v in tree.items()}
    if isinstance(example, float) and isinstance(tree, str):
        try:
            return float(tree)
        except ValueError:
            return tree
    return tree


def _problem(key: str, value: Any, example: Any) -> str | None:
    """What is wrong with ``value`` for ``key`` whose bundled value is ``example`` (None when fine)."""
    if isinstance(example, dict):
        if not isinstance(value, dict):
            return f"must be a section (mapping), got {type(value).__name__}"
        for sub, val in value.items():
            known, ex = _lookup(f"{key}.{sub}")
            if known:
                found = _problem(f"{key}.{sub}", val, ex)
                if found:
                    return found if found.startswith(f"{key}.{sub}") else f"{key}.{sub} {found}"
        return None
    if value is None and key in NULLABLE:
        return None
    if isinstance(example, bool):
        return None if isinstance(value, bool) else f"must be true or false, got {value!r:.60}"
    if isinstance(example, int):
        if isinstance(value, bool) or not isinstance(value, int):
            return f"must be an integer, got {value!r:.60}"
        low, high = INT_RANGES.get(key, (1, MODEL_INT_MAX) if key.startswith("model.") else (0, 2**31 - 1))
        return None if low <= value <= high else f"must be between {low} and {high}, got {value!r:.60}"
    if isinstance(example, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"must be a number, got {value!r:.60}"
        in_range = abs(value) <= FLOAT_ABS_MAX  # compared before any float conversion: huge ints overflow floats
        return None if in_range and math.isfinite(value) else \
            f"must be a finite number of at most {FLOAT_ABS_MAX:g} in size, got {value!r:.60}"
    if isinstance(example, str):
        return None if isinstance(value, str) else f"must be a string, got {value!r:.60}"
    if isinstance(example, list):
        if key in STRING_OR_LIST and isinstance(value, str):
            return None
        if isinstance(value, list) and not value and key in MAY_BE_EMPTY:
            return None
        if not isinstance(value, list) or not value:
            return f"must be a non-empty list, got {value!r:.60}"
        if example:
            for item in value:
                found = _problem(key, item, example[0])
                if found:
                    return f"entries {found}"
        return None
    if example is None:  # optional value: a scalar or null
        if isinstance(value, (dict, list)):
            return f"must be a single value or null, got {type(value).__name__}"
        if isinstance(value, float) and not math.isfinite(value):
            return f"must be finite, got {value!r}"
    return None


def check_config_types(cfg: dict[str, Any], source: str) -> None:
    """Raise `ConfigError` naming ``source`` and the key for the first value of a wrong type or range.

    Float-valued keys given as ``1e-3`` (a string to PyYAML) are converted in place.
    """
    for section in list(cfg):
        known, example = _lookup(str(section))
        if known:
            cfg[section] = _coerce_floats(cfg[section], example)
    for section in REQUIRED_SECTIONS:
        if section not in cfg:
            continue
        if not isinstance(cfg[section], dict):
            raise ConfigError(f"{source}: '{section}' must be a section (mapping)")
    for section, value in cfg.items():
        known, example = _lookup(str(section))
        if known and isinstance(example, dict):
            found = _problem(str(section), value, example)
            if found:
                raise ConfigError(f"{source}: {found if found.startswith(str(section)) else f'{section} {found}'}")


def check_override_type(item: str, key: str, value: Any) -> Any:
    """The same check for one ``--set key=value``; returns the value (``1e-3`` text as a float)."""
    known, example = _lookup(key)
    if known:
        value = _coerce_floats(value, example)
        found = _problem(key, value, example)
        if found:
            raise ConfigError(f"override {item!r}: {found if found.startswith(key) else f'{key} {found}'}")
    return value


def require_sections(cfg: dict[str, Any], sections: tuple[str, ...], source: str) -> None:
    """A config used for training must have these sections (complete, as `check_config_types` ensures)."""
    missing = [name for name in sections if not isinstance(cfg.get(name), dict)]
    if missing:
        raise ConfigError(f"{source}: no {', '.join(missing)} section; start from a bundled config (tiny, paper)")


def dataclass_from_section(cls: type, section: str, data: Any) -> Any:
    """A typed config section (a dataclass) from its mapping; unknown keys are refused by name."""
    import dataclasses
    from collections.abc import Mapping

    if not isinstance(data, Mapping):
        raise ConfigError(f"{section}: expected a mapping, got {type(data).__name__}")
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(f"{section}: unknown key(s) {', '.join(f'{section}.{k}' for k in unknown)} (known: "
                          f"{', '.join(sorted(known))})")
    return cls(**dict(data))
