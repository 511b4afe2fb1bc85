"""Command-line options made from typed config fields: one declaration gives the option its default and help.

`section_option(LidarParams, "height", "--lidar-height")` is a Typer option whose default and help are the
field's (plus what ``more`` adds); ``override=True`` makes an option that defaults to None, "take the config's value" (``--epochs``
over ``train.epochs``). Each option remembers the field it came from (`SETTING`), so a test can check every
command's defaults against the sections.
"""

from __future__ import annotations

from typing import Any

from admbench.config.fields import default_of, help_of
from admbench.config.preprocess import ImuParams, LidarParams, RadarGrid, RgbParams, StoreParams
from admbench.config.sections import SECTIONS

#: The option attribute naming (section class, field name, override) of a made option.
SETTING = "admbench_setting"
#: Dotted prefix of each section's keys in messages and help.
SECTION_NAMES: dict[type, str] = {**{cls: name for name, cls in SECTIONS.items()}, LidarParams: "lidar",
                                  RgbParams: "rgb", RadarGrid: "radar", ImuParams: "imu", StoreParams: "store"}


def section_option(cls: type, name: str, *flags: str, override: bool = False, more: str = "", **extra: Any):
    """A Typer option declaring ``cls.name`` on the command line; ``more``: what the command adds to its help."""
    import typer

    text = help_of(cls, name).rstrip(".")
    if override:
        text += f" (overrides {SECTION_NAMES[cls]}.{name})"
    text = f"{text}. {more}" if more else f"{text}."
    meta = {k: extra.pop(k) for k in ("min", "max") if k in extra}
    info = typer.Option(None if override else default_of(cls, name), *flags, help=text, **meta, **extra)
    setattr(info, SETTING, (cls, name, override))
    return info
