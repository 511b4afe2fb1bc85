"""Command-line options made from typed config fields: one declaration gives the option its default and help.

`section_option(LidarParams, "height", "--lidar-height")` is a Typer option whose default and help are the
field's (plus what ``more`` adds); ``override=True`` makes an option that defaults to None, "take the config's value"
(``--epochs`` over ``train.epochs``). Each option remembers the field it came from (`SETTING`), so a test can check
every command's defaults against the sections.
"""

from __future__ import annotations

from typing import Any

from admbench.config.fields import default_of, help_of
from admbench.config.preprocess import (
    CarlaLocReader,
    ImuParams,
    KittiReader,
    LidarParams,
    RadarGrid,
    RgbParams,
    RosbagReader,
    StoreParams,
)
from admbench.config.sections import SECTIONS

#: The option attribute naming (section class, field name, override) of a made option.
SETTING = "admbench_setting"
#: Dotted prefix of each section's keys in messages and help.
SECTION_NAMES: dict[type, str] = {**{cls: name for name, cls in SECTIONS.items()}, LidarParams: "lidar",
                                  RgbParams: "rgb", RadarGrid: "radar", ImuParams: "imu", StoreParams: "store",
                                  KittiReader: "reader", CarlaLocReader: "reader", RosbagReader: "reader"}


def option_default(cls: type, name: str, override: bool = False) -> Any:
    """The default an option made by `section_option` has: the field's (a list as comma text), None to override."""
    if override:
        return None
    value = default_of(cls, name)
    return ",".join(map(str, value)) if isinstance(value, list) else value


def section_option(cls: type, name: str, *flags: str, override: bool = False, more: str = "", **extra: Any):
    """A Typer option declaring ``cls.name`` on the command line; ``more``: what the command adds to its help.

    A list field is a comma-list option (``--sensors lidar,imu``)."""
    import typer

    text = help_of(cls, name).rstrip(".")
    if override:
        text += f" (overrides {SECTION_NAMES[cls]}.{name})"
    text = f"{text}. {more}" if more else f"{text}."
    meta = {k: extra.pop(k) for k in ("min", "max") if k in extra}
    info = typer.Option(option_default(cls, name, override), *flags, help=text, **meta, **extra)
    setattr(info, SETTING, (cls, name, override))
    return info
