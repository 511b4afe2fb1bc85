"""`train --resume` takes explicit changes of the lr, the epochs and the lr schedule (applied from the next epoch
and recorded in the run), refuses a changed other key naming both values, and never speaks of keys not given."""

from __future__ import annotations

import json
import logging

import pytest
import yaml

from admbench.checkpoints.files import load_checkpoint
from admbench.cli.main import main
from admbench.errors import ConfigError
from admbench.train.resume_changes import RECORD, apply_changes, explicit_changes
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL

FAST = SMALL + ["train.logger=none", "model.sensors=[imu]"]   # SMALL sets train.stride=2 (the default is 1)


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("s") / "fake.zarr", frames=24)


def _train(store, run, *extra, sets=FAST) -> int:
    args = ["train", "tiny", "--store", str(store), "--out", str(run), "--quiet", "--val-sequences", ""]
    for item in sets:
        args += ["--set", item]
    return main(args + list(extra))


def _rows(run):
    return [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]


def test_resume_with_a_new_lr_trains_on_with_it_and_records_it(store, tmp_path, capsys, caplog):
    run = tmp_path / "run"
    assert _train(store, run, "--epochs", "1") == 0
    capsys.readouterr()
    with caplog.at_level(logging.WARNING):
        assert _train(store, run, "--resume", "--epochs", "2", "--set", "train.lr=0.0005", "--device", "cpu") == 0
    out = capsys.readouterr()
    assert "changed on --resume" in out.out and "train.lr 0.001 -> 0.0005 from epoch 2" in out.out
    assert not [r for r in caplog.records if r.levelno >= logging.WARNING], caplog.records  # nothing warned
    assert [r["lr"] for r in _rows(run)] == [0.001, 0.0005]
    ckpt = load_checkpoint(run)
    assert ckpt["epoch"] == 2 and ckpt["config"]["train"]["lr"] == 0.0005
    assert [g["lr"] for g in ckpt["optimizer"]["param_groups"]] == [0.0005]
    assert yaml.safe_load((run / "config.yaml").read_text())["train"]["lr"] == 0.0005
    changes = json.loads((run / RECORD).read_text())["resume_changes"]
    assert [(c["key"], c["from"], c["to"], c["first_epoch"]) for c in changes] == [
        ("train.lr", 0.001, 0.0005, 2), ("train.epochs", 1, 2, 2)]


def test_settings_not_given_are_not_compared_and_the_run_keeps_them(store, tmp_path, capsys, caplog):
    run = tmp_path / "run"
    assert _train(store, run, "--epochs", "1") == 0
    capsys.readouterr()
    with caplog.at_level(logging.INFO):   # resumed without the run's --set list: its stride 2 stays, unsaid
        assert _train(store, run, "--resume", "--epochs", "2", sets=[]) == 0
    said = capsys.readouterr()
    text = said.out + said.err + " ".join(r.getMessage() for r in caplog.records)
    assert "train.stride" not in text and "(given" not in text and "ignored" not in text
    assert load_checkpoint(run)["config"]["train"]["stride"] == 2 and len(_rows(run)) == 2


def test_a_changed_setting_outside_the_whitelist_is_refused_naming_both_values(store, tmp_path, capsys):
    run = tmp_path / "run"
    assert _train(store, run, "--epochs", "1") == 0
    before = (run / "metrics.jsonl").read_text()
    capsys.readouterr()
    assert _train(store, run, "--resume", "--epochs", "2", "--set", "train.window=5") == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert err.startswith("error: --resume: train.window is 4 in the run, given 5; a resumed run may change only "
                          "train.lr, train.epochs, train.schedule"), err
    assert (run / "metrics.jsonl").read_text() == before and load_checkpoint(run)["epoch"] == 1
    assert not (run / RECORD).exists()


def test_apply_changes_takes_the_whitelist_moves_the_device_and_skips_equal_values():
    run_cfg = {"train": {"lr": 0.001, "epochs": 2, "schedule": "constant", "device": "auto", "window": 4},
               "model": {"sensors": "LIO"}}
    cfg, made = apply_changes(run_cfg, {"train.lr": 0.001, "train.schedule": "cosine", "train.device": "cpu",
                                        "model.sensors": "LIO"}, done_epochs=2)
    assert cfg["train"]["schedule"] == "cosine" and cfg["train"]["device"] == "cpu"
    assert made == [{"key": "train.schedule", "from": "constant", "to": "cosine", "first_epoch": 3}]
    assert run_cfg["train"]["schedule"] == "constant"   # the run's own config is not changed in place
    with pytest.raises(ConfigError, match=r"model.sensors is 'LIO' in the run, given 'LVIO'"):
        apply_changes(run_cfg, {"model.sensors": "LVIO"}, done_epochs=2)
    with pytest.raises(ConfigError, match="train.lr"):
        apply_changes(run_cfg, {"train.lr": -1.0}, done_epochs=2)   # a changed value out of range
    assert explicit_changes(cfg, ["train.lr=5", "model.sensors=LVIO"], epochs=7) == {
        "train.lr": 0.001, "model.sensors": "LIO", "train.epochs": 7}
