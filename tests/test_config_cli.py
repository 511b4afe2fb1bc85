"""Configuration files and the CLI entry point."""

import subprocess
import sys

import pytest

from admbench import __version__
from admbench.config import CONFIG_VERSION, apply_overrides, load_config
from admbench.errors import ConfigError


def test_config_version_is_checked(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text(f"config_version: {CONFIG_VERSION}\nmodel:\n  d: 64\n")
    assert load_config(good, ["model.d=128"])["model"]["d"] == 128
    bad = tmp_path / "bad.yaml"
    bad.write_text("config_version: 999\n")
    with pytest.raises(ConfigError, match="config_version"):
        load_config(bad)


def test_override_typos_are_errors():
    with pytest.raises(ConfigError, match="unknown key"):
        apply_overrides({"model": {"d": 1}}, ["model.dd=2"])
    with pytest.raises(ConfigError, match="key.sub=value"):
        apply_overrides({"a": 1}, ["a"])


def test_cli_version_and_help():
    out = subprocess.run([sys.executable, "-m", "admbench.cli.main", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and __version__ in out.stdout
    out = subprocess.run([sys.executable, "-m", "admbench.cli.main", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "Usage" in out.stdout
