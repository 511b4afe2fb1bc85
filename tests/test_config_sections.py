"""`Sections.to_dict` is the resolved config as written; `with_values` changes the typed form and the record."""

import pytest
import yaml

from admbench.config import Sections, load_config, load_sections
from admbench.errors import ConfigError


@pytest.mark.parametrize("overrides", [[], ["model.sensors=LIO", "train.lr=1e-3", "train.device=cpu"],
                                       ["data.augment.mirror_prob=0.5", "model.lidar_channels=[4,8,8]"]])
def test_to_dict_is_the_resolved_config_byte_for_byte(overrides):
    sections = load_sections("tiny", overrides)
    resolved = load_config("tiny", overrides)
    assert sections.to_dict() == resolved
    assert yaml.safe_dump(sections.to_dict(), sort_keys=False) == yaml.safe_dump(resolved, sort_keys=False)
    assert Sections.from_config(sections.to_dict()).to_dict() == resolved   # written, read back: the same


def test_a_sensor_set_stays_named_in_the_record_and_listed_in_the_typed_section():
    sections = load_sections("tiny", ["model.sensors=LIO"])
    assert sections.to_dict()["model"]["sensors"] == "LIO" and sections.model.sensors == ["lidar", "imu"]


def test_with_values_changes_both_forms_in_place_and_leaves_the_original():
    sections = load_sections("tiny")
    changed = sections.with_values({"train.epochs": 3, "train.device": "cpu"})
    assert (changed.train.epochs, changed.train.device) == (3, "cpu")
    record = changed.to_dict()
    assert (record["train"]["epochs"], record["train"]["device"]) == (3, "cpu")
    assert list(record["train"]) == list(sections.to_dict()["train"])   # the keys keep their places
    assert sections.train.epochs != 3 and sections.to_dict()["train"]["epochs"] != 3
    assert sections.with_values({}) is sections
    with pytest.raises(ConfigError, match="train.epochs"):
        sections.with_values({"train.epochs": 0})   # checked as the section checks a config value
    with pytest.raises(ValueError, match="train.epoch"):
        sections.with_values({"train.epoch": 2})


def test_sections_made_in_python_give_a_plain_mapping():
    base = load_sections("tiny")
    made = Sections(model=base.model, loss=base.loss, train=base.train, data=base.data)
    text = yaml.safe_dump(made.to_dict(), sort_keys=False)   # tuples would not dump
    assert Sections.from_config(yaml.safe_load(text)).model == base.model
