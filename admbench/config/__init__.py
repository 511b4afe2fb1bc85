"""Configuration: typed sections (the one source of defaults, types, ranges and allowed values) and the loader.

`admbench.config.load_config` reads a bundled or user YAML file (overrides of the defaults only) plus
``--set`` values into a complete, checked config; `Sections.from_config` types it, and `load_sections` does
both: the typed sections are what a command hands down (a mapping is only written and read back: config.yaml,
a checkpoint's config). Preprocessing parameters are `admbench.config.preprocess`; command-line options are made
from the sections by `admbench.config.options`.
Kept free of heavy imports, so that `--help` stays fast.
"""

from admbench.config.loader import (
           CONFIG_VERSION,
           apply_overrides,
           bundled_configs,
           dump_config,
           load_config,
           load_sections,
)
from admbench.config.sections import KNOWN_SECTIONS, SECTIONS, Sections

__all__ = ["CONFIG_VERSION", "KNOWN_SECTIONS", "SECTIONS", "Sections", "apply_overrides", "bundled_configs",
           "dump_config", "load_config", "load_sections"]
