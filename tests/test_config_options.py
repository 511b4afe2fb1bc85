"""Every command-line option that sets a config value takes its default from the typed section that declares it."""

from __future__ import annotations

import inspect

import typer

from admbench.config.fields import default_of, help_of
from admbench.config.options import SETTING, option_default


def _commands():
    """(name, click command) of every leaf command of `admbench`."""
    from admbench.cli.main import app

    def walk(cmd, path):
        if hasattr(cmd, "commands"):
            for name, sub in sorted(cmd.commands.items()):
                yield from walk(sub, [*path, name])
        else:
            yield " ".join(path), cmd

    yield from walk(typer.main.get_command(app), [])


def _declared(cmd) -> dict[str, tuple[type, str, bool]]:
    """Parameter name -> (section class, field, override) of the options a command made from a section."""
    out = {}
    for name, param in inspect.signature(cmd.callback).parameters.items():
        setting = getattr(param.default, SETTING, None)
        if setting is not None:
            out[name] = setting
    return out


def test_every_section_option_defaults_to_its_section():
    seen = {}
    for path, cmd in _commands():
        declared = _declared(cmd)
        seen[path] = declared
        by_name = {p.name: p for p in cmd.params}
        for name, (cls, field, override) in declared.items():
            param = by_name[name]
            want = option_default(cls, field, override)
            assert param.default == want, f"admbench {path} {param.opts[0]}: default {param.default!r}, " \
                                          f"{cls.__name__}.{field} says {want!r}"
            if not override:   # a comma list reads back as the field's value
                assert want == default_of(cls, field) or want.split(",") == default_of(cls, field)
            assert help_of(cls, field).rstrip(".") in (param.help or ""), f"admbench {path} {param.opts[0]}"
    assert {"epochs", "device"} <= set(seen["train"])
    assert "device" in seen["predict"]
    for fmt in ("kitti", "carla-loc", "rosbag"):
        assert {"min_range", "max_range", "depth_jump", "rgb_height", "shard_frames"} <= set(seen[f"preprocess {fmt}"])
    assert {"imu_max_gap", "lidar_height", "fov_up"} <= set(seen["preprocess kitti"])
    assert {"radar_x_min", "radar_resolution", "radar_density", "test_towns", "imu_warmup"} <= \
        set(seen["preprocess carla-loc"])
    assert "lidar_topic" in seen["preprocess rosbag"] and "sensors" in seen["preprocess kitti"]


def test_an_option_spelled_like_a_section_option_is_one_or_takes_its_value_elsewhere():
    """In `train` and `preprocess`, a flag that one command makes from a section is made from it in every
    command -- or defaults to None (the value comes from elsewhere: carla-loc estimates its LiDAR geometry)."""
    commands = [(path, cmd) for path, cmd in _commands() if path.split()[0] in ("train", "preprocess")]
    flags = {}
    for _, cmd in commands:
        declared = _declared(cmd)
        for param in cmd.params:
            if param.name in declared:
                flags.setdefault(param.opts[0], declared[param.name][:2])
    for path, cmd in commands:
        declared = _declared(cmd)
        for param in cmd.params:
            if param.opts and param.opts[0] in flags and param.name not in declared:
                assert param.default is None, f"admbench {path} {param.opts[0]}: a literal default " \
                                              f"{param.default!r}; make it with section_option"
