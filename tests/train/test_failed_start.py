"""A start that fails, or is interrupted before its first checkpoint, leaves nothing behind: the same command
then simply works (no "already holds a run; pass --resume", no "no checkpoint yet ... --overwrite")."""

from __future__ import annotations

import pytest

from admbench.cli.main import main
from tests.train.fake_store import make_fake_store

TINY = ["model.d_model=16", "model.expert_hidden=16", "model.ffn_hidden=16", "model.head_hidden=16",
        "model.router_hidden=16", "model.imu_hidden=16", "model.lidar_channels=[4,8,8]",
        "model.lidar_motion_channels=[8,8]", "train.window=4", "train.stride=2", "model.sensors=LIO"]


def _train(store, out, *extra):
    args = ["train", "tiny", "--store", str(store), "--out", str(out), "--epochs", "1", "--quiet"]
    for s in TINY:
        args += ["--set", s]
    return main([*args, *extra])


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("start") / "s.zarr", frames=24)


def test_a_missing_store_leaves_no_folder(tmp_path, store, capsys):
    out = tmp_path / "runs" / "t1"
    assert _train(tmp_path / "nowhere.zarr", out) == 2
    assert "no such store" in capsys.readouterr().err
    assert not out.exists()
    assert _train(store, out) == 0


def test_too_few_frames_leaves_the_existing_empty_folder_empty(tmp_path, store, capsys):
    out = tmp_path / "t2"
    out.mkdir()
    assert _train(store, out, "--set", "train.window=40") == 2
    assert "0 windows" in capsys.readouterr().err
    assert out.is_dir() and list(out.iterdir()) == []
    assert _train(store, out) == 0


def test_ctrl_c_in_the_first_epoch_leaves_nothing_and_the_same_command_trains(tmp_path, store, monkeypatch):
    import admbench.train.trainer as trainer

    real = trainer.save_checkpoint

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    out = tmp_path / "t3"
    monkeypatch.setattr(trainer, "save_checkpoint", interrupted)
    assert _train(store, out) == 130
    assert not out.exists()
    monkeypatch.setattr(trainer, "save_checkpoint", real)
    assert _train(store, out) == 0
    assert (out / "checkpoints" / "latest").is_file()


def test_a_failed_resume_keeps_the_run(tmp_path, store, monkeypatch):
    import admbench.train.trainer as trainer

    out = tmp_path / "t4"
    assert _train(store, out) == 0
    before = sorted(p.relative_to(out) for p in out.rglob("*"))

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(trainer, "save_checkpoint", interrupted)
    assert _train(store, out, "--resume", "--epochs", "2") == 130
    assert set(before) <= set(p.relative_to(out) for p in out.rglob("*"))
