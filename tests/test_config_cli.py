"""Configuration files and the CLI entry point."""

import subprocess
import sys

import pytest

from admbench import __version__
from admbench.config import CONFIG_VERSION, apply_overrides, load_config
from admbench.errors import ConfigError


def test_config_version_is_checked(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text(f"config_version: {CONFIG_VERSION}\nmodel:\n  d_model: 64\n")
    assert load_config(good, ["model.d_model=128"])["model"]["d_model"] == 128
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


def test_config_values_are_type_and_range_checked(tmp_path):
    assert load_config("tiny", ["train.lr=1e-3"])["train"]["lr"] == 0.001  # PyYAML's '1e-3' text, as a float
    for override, problem in [("model.d_model=1e3", "model.d_model must be an integer"),
                              ("model.d_model=100000", "model.d_model must be between 1 and 8192"),
                              ("train.lr=fast", "train.lr must be a number"),
                              ("train.lr=.inf", "train.lr must be a finite number"),
                              ("train.lr=" + "9" * 400, "train.lr must be a finite number"),
                              ("model.lidar_channels=[8, x]", "model.lidar_channels entries must be an integer"),
                              ("loss.balance=1", "loss.balance must be true or false"),
                              ("train.lr=[1", "not valid YAML")]:
        with pytest.raises(ConfigError, match=f"override '{override}'.*{problem}".replace("[", r"\[")):
            load_config("tiny", [override])
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"config_version: {CONFIG_VERSION}\nmodel:\n  heads: two\n")
    with pytest.raises(ConfigError, match=r"bad.yaml: model.heads must be an integer, got 'two'"):
        load_config(bad)
    bad.write_text(f"config_version: {CONFIG_VERSION}\ntrain:\n  lr: 0.1\n")
    partial = load_config(bad)["train"]  # keys left out take the typed section's defaults
    assert partial["lr"] == 0.1 and partial["optimizer"] == "adamw" and partial["batch_size"] == 4
    bad.write_text(f"config_version: {CONFIG_VERSION}\nmodel: [1\n")
    with pytest.raises(ConfigError, match=r"bad.yaml: not valid YAML: .* at line 3, column 1$"):
        load_config(bad)
    bad.write_bytes(b"config_version: 1\nmodel:\n  heads: \xff\n")
    with pytest.raises(ConfigError, match=r"bad.yaml: not UTF-8 text \(byte 34\)"):
        load_config(bad)


def test_unknown_top_level_sections_are_refused_by_name(tmp_path):
    from admbench.config import KNOWN_SECTIONS
    from admbench.config import load_config as load

    assert set(KNOWN_SECTIONS) == set(load("paper"))  # a loaded config has every section
    bad = tmp_path / "typo.yaml"
    bad.write_text(f"config_version: {CONFIG_VERSION}\ntranin:\n  lr: 0.1\n")
    with pytest.raises(ConfigError, match=r"typo.yaml: unknown section\(s\) 'tranin' \(known: config_version, model, "
                                          r"loss, train, data\)"):
        load_config(bad)


BOMB = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n" for p, c in zip("abcdefgh", "bcdefghi"))


def test_alias_bombs_are_refused_in_config_files_and_set_values(tmp_path):
    bad = tmp_path / "bomb.yaml"
    bad.write_text(f"config_version: {CONFIG_VERSION}\n" + BOMB)
    with pytest.raises(ConfigError, match="bomb.yaml: the YAML expands to more than"):
        load_config(bad)
    flow = "{" + BOMB.strip().replace("\n", ", ") + "}"
    with pytest.raises(ConfigError, match=r"override 'train.lr=.*': the YAML expands to more than"):
        load_config("tiny", ["train.lr=" + flow])


def test_epochs_bound_is_enforced_for_config_and_option(tmp_path, capsys):
    from admbench.cli.main import main
    from admbench.train.config import TrainConfig

    with pytest.raises(ConfigError, match="train.epochs: 1000001 must be between 1 and 1000000"):
        TrainConfig(epochs=10**6 + 1)
    assert TrainConfig(epochs=10**6).epochs == 10**6
    with pytest.raises(ConfigError, match="train.epochs"):
        load_config("tiny", ["train.epochs=1000000000000"])
    code = main(["train", "tiny", "--store", str(tmp_path / "none.zarr"), "--out", str(tmp_path / "run"),
                 "--epochs", "1000000000000"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "train.epochs: 1000000000000 must be between 1 and 1000000" in err[0]
    assert not (tmp_path / "run").exists()


def test_bad_augment_config_is_a_config_error():
    from admbench.windows.dataset import Augment

    with pytest.raises(ConfigError, match=r"data.augment: unknown key\(s\) data.augment.imu_nois \(known: "):
        Augment.from_config({"imu_nois": 0.1})
    with pytest.raises(ConfigError, match=r"data.augment.mirror_prob: 2 must be a probability in \[0, 1\]"):
        Augment.from_config({"mirror_prob": 2})
    with pytest.raises(ConfigError, match="data.augment: must be a section"):
        Augment.from_config([1, 2])
    with pytest.raises(ConfigError, match="degradation"):
        Augment.from_config({"degrade": ["imu=bogus"]})
    assert Augment.from_config({"imu_noise": 0.1, "degrade": ["imu=noise:2"], "degrade_prob": 0.5}).active


@pytest.mark.parametrize("value", ["!!timestamp x", "!!int abc", "!!bool maybe", "!!int", "!!timestamp 2001-13-45",
                                   "!!float .", "2001-13-45", "2001-02-30"])
def test_a_value_that_does_not_fit_its_tag_is_one_error_naming_the_file(tmp_path, value):
    from admbench.yaml_io import load_yaml

    with pytest.raises(ConfigError, match=r"^spec.yaml: not valid YAML: a value does not fit its type"):
        load_yaml(f"a: 1\nb: {value}\n", "spec.yaml")
    assert load_yaml("a: !!int 0x1f\nb: !!timestamp 2001-12-14\n", "spec.yaml")["a"] == 31


@pytest.mark.parametrize("text", ["a: b\x07c\n", "a: 1\x00\n", "\x1b[0m: 1\n"])
def test_a_non_printable_character_is_one_error_naming_the_file(text):
    from admbench.yaml_io import load_yaml

    with pytest.raises(ConfigError, match=r"^spec.yaml: not valid YAML: unacceptable character"):
        load_yaml(text, "spec.yaml")
