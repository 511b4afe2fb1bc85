"""An unknown key is refused by name wherever a config value enters: a file, `--set`, a typed section, the
preprocessing parameters."""

from __future__ import annotations

import pytest

from admbench.config import CONFIG_VERSION, Sections, load_config
from admbench.config.data import Augment, DataConfig
from admbench.config.model import LossConfig, ModelConfig
from admbench.config.train import TrainConfig
from admbench.errors import ConfigError

NESTED = [("model", "d_modle"), ("loss", "lamda_bal"), ("train", "optimiser"), ("data", "motion_fram"),
          ("data.augment", "imu_nois")]


def _yaml(section: str, key: str) -> str:
    lines, indent = [f"config_version: {CONFIG_VERSION}"], ""
    for part in section.split("."):
        lines.append(f"{indent}{part}:")
        indent += "  "
    return "\n".join([*lines, f"{indent}{key}: 1"]) + "\n"


@pytest.mark.parametrize("section, key", NESTED)
def test_a_file_with_an_unknown_key_is_refused_naming_file_and_key(tmp_path, section, key):
    path = tmp_path / "typo.yaml"
    path.write_text(_yaml(section, key))
    with pytest.raises(ConfigError, match=rf"typo.yaml: {section}: unknown key\(s\) {section}\.{key} \(known: "):
        load_config(path)


@pytest.mark.parametrize("section, key", NESTED)
def test_an_unknown_set_key_is_refused_by_name(section, key):
    with pytest.raises(ConfigError, match=rf"override '{section}\.{key}=1': unknown key '{section}\.{key}'"):
        load_config("tiny", [f"{section}.{key}=1"])


@pytest.mark.parametrize("cls, section, key", [(ModelConfig, "model", "d_modle"), (LossConfig, "loss", "lamda_bal"),
                                               (TrainConfig, "train", "optimiser"), (DataConfig, "data", "augmnt")])
def test_each_typed_section_refuses_an_unknown_key_by_name(cls, section, key):
    with pytest.raises(ConfigError, match=rf"^{section}: unknown key\(s\) {section}\.{key} \(known: "):
        cls.from_dict({key: 1})


def test_the_augment_section_refuses_an_unknown_option_by_name():
    with pytest.raises(ConfigError, match=r"^data.augment: unknown key\(s\) data.augment.dropout "):
        Augment.from_config({"dropout": 0.5})


def test_a_checkpoint_config_with_an_unknown_key_is_refused_when_typed():
    cfg = load_config("tiny")
    cfg["data"]["augment"]["mirror"] = 0.5   # e.g. a config written by hand, never through load_config
    with pytest.raises(ConfigError, match=r"data.augment: unknown key\(s\) data.augment.mirror "):
        Sections.from_config(cfg)


@pytest.mark.parametrize("stream, key", [("lidar", "heigth"), ("rgb", "widht"), ("radar", "x_mx")])
def test_an_unknown_preprocessing_parameter_is_refused_by_name(stream, key):
    from admbench.preprocess.transforms import resolve_params

    with pytest.raises(ConfigError, match=rf"^{stream}: unknown key\(s\) {stream}\.{key} \(known: "):
        resolve_params([stream], {stream: {key: 1}})


def test_an_unknown_store_parameter_is_refused_by_name(tmp_path):
    from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
    from admbench.preprocess.readers.base import DatasetSpec

    with pytest.raises(ConfigError, match=r"^store: unknown key\(s\) store.shard_frame "):
        run_preprocess({"store": {"shard_frame": 8}}, PreprocessRequest(DatasetSpec(dataset="none", sources=[]),
                                                                        tmp_path / "s.zarr"))
    assert not (tmp_path / "s.zarr").exists()
