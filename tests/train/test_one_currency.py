"""The typed config travels whole: parsed once per command, handed down as `Sections` with a typed request."""

import inspect

import pytest
import torch

from admbench.checkpoints.files import load_checkpoint
from admbench.cli.main import main
from admbench.config import Sections, load_sections
from admbench.preprocess.pipeline import run_preprocess
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training
from admbench.train.trainer import train
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL

FAST = SMALL + ["train.logger=none", "model.sensors=[imu]"]


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("s") / "fake.zarr", frames=24)


@pytest.fixture
def parses(monkeypatch):
    """Every entry into `Sections.from_config`, counted (also the ones handed sections already parsed)."""
    calls = []
    original = Sections.from_config.__func__

    def counting(cls, cfg):
        calls.append(type(cfg).__name__)
        return original(cls, cfg)

    monkeypatch.setattr(Sections, "from_config", classmethod(counting))
    return calls


def test_a_training_run_parses_its_config_once(store, tmp_path, parses):
    sections = load_sections("tiny", FAST + ["train.epochs=1"])
    assert parses == ["dict"]
    # held-in validation and the training subset: every dataset, the model and the trainer take the sections
    result = run_training(sections, TrainingRequest(tmp_path / "run", stores=[store], progress=False))
    assert result.history and "val/ate_raw_m" in result.history[-1]
    assert parses == ["dict"]


def test_the_train_command_parses_once_and_a_resume_once_more_for_the_checkpoints_config(store, tmp_path, parses):
    args = ["train", "tiny", "--store", str(store), "--out", str(tmp_path / "run"), "--quiet", "--val-sequences", ""]
    for s in FAST:
        args += ["--set", s]
    assert main(args + ["--epochs", "1"]) == 0
    assert parses == ["dict"]
    parses.clear()
    assert main(args + ["--epochs", "2", "--resume"]) == 0
    assert parses == ["dict", "dict"]   # the command's config, and the run's own (its checkpoint's), once each
    assert load_checkpoint(tmp_path / "run")["epoch"] == 2


def test_the_entry_points_take_few_parameters():
    for function in (run_training, run_preprocess, train):
        assert len(inspect.signature(function).parameters) <= 4, function.__name__
    assert list(inspect.signature(run_training).parameters) == ["sections", "request"]
    assert list(inspect.signature(run_preprocess).parameters) == ["params", "request"]


def test_the_request_overrides_are_applied_once_to_the_sections_and_their_record(store, tmp_path):
    sections = load_sections("tiny", FAST + ["train.epochs=1"])
    result = run_training(sections, TrainingRequest(tmp_path / "run", stores=[store], val_sequences=[],
                                                    progress=False, epochs=2, device="cpu"))
    ckpt = load_checkpoint(tmp_path / "run")
    assert ckpt["epoch"] == 2
    assert ckpt["config"]["train"]["epochs"] == 2 and ckpt["config"]["train"]["device"] == "cpu"
    written = torch.load(result.last_checkpoint, weights_only=True)["config_yaml"]
    assert (tmp_path / "run" / "config.yaml").read_text() == written
    assert sections.train.epochs == 1 and sections.to_dict()["train"]["epochs"] == 1   # the caller's are untouched
