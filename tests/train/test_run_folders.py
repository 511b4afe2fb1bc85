"""Run folders as safe as stores: marker, writer lock, --resume / --overwrite, torn metrics rows, unwritable --out."""

import errno
import json
import logging
import os
import socket

import pytest
import torch

from admbench.checkpoints.files import load_checkpoint
from admbench.cli.main import main
from admbench.config import load_sections
from admbench.errors import AdmbenchError
from admbench.ownership import MARKER, read_marker, write_marker
from admbench.store.lock import LOCK_FILE
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training
from admbench.train.run_folder import RunFolderError, folder_lock
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL

FAST = SMALL + ["train.logger=none", "model.sensors=[imu]"]


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("s") / "fake.zarr", frames=24)


def cfg(*extra):
    return load_sections("tiny", FAST + ["train.epochs=1"] + list(extra))


def train(store, run, **kw):
    return run_training(kw.pop("config", None) or cfg(), TrainingRequest(run, stores=[store], val_sequences=[],
                                                                         progress=False, **kw))


def cli(store, run, *extra):
    args = ["train", "tiny", "--store", str(store), "--out", str(run), "--quiet", "--val-sequences", "",
            "--epochs", "1"]
    for s in FAST:
        args += ["--set", s]
    return main(args + list(extra))


def one_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_run_folder_gets_a_run_marker_and_no_lock_is_left(store, tmp_path):
    train(store, tmp_path / "run")
    assert read_marker(tmp_path / "run")["admbench_output"] == "run"
    assert not (tmp_path / "run" / LOCK_FILE).exists()


def test_a_second_writer_fails_at_once_naming_the_holder(store, tmp_path, capsys):
    run = tmp_path / "run"
    train(store, run)
    lock = folder_lock(run)
    lock.acquire()  # a training run of this process holds it, as a live one of another process would
    try:
        for extra in ((), ("--resume", "--epochs", "2"), ("--overwrite",)):
            assert cli(store, run, *extra) == 2
            line = one_line(capsys)
            assert "another training run is writing this run folder" in line, line
            assert f"pid {os.getpid()} on host {socket.gethostname()}" in line
        with pytest.raises(RunFolderError, match="another training run"):
            train(store, run, resume=True, epochs=2)
    finally:
        lock.release()
    assert load_checkpoint(run)["epoch"] == 1  # untouched
    assert train(store, run, resume=True, epochs=2).history[-1]["epoch"] == 2


def test_a_stale_lock_of_a_dead_process_is_taken_over(store, tmp_path, caplog):
    import subprocess
    import sys

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    run = tmp_path / "run"
    run.mkdir()
    (run / LOCK_FILE).write_text(json.dumps({"pid": dead.pid, "host": socket.gethostname(), "started": "x"}))
    with caplog.at_level(logging.WARNING):
        train(store, run)  # a folder holding only a stale lock is an empty folder
    assert any("took over the lock" in r.getMessage() for r in caplog.records)
    assert not (run / LOCK_FILE).exists()


def test_an_existing_run_needs_resume_or_overwrite(store, tmp_path, capsys):
    run = tmp_path / "run"
    assert cli(store, run) == 0
    capsys.readouterr()
    before = (run / "checkpoints" / "epoch_0001.pt").read_bytes()
    assert cli(store, run) == 2
    line = one_line(capsys)
    assert "--resume" in line and "--overwrite" in line and str(run) in line
    assert (run / "checkpoints" / "epoch_0001.pt").read_bytes() == before
    with pytest.raises(RunFolderError, match="pass --resume to continue it or --overwrite to replace it"):
        train(store, run)
    assert cli(store, run, "--resume", "--overwrite") == 2
    assert "exclude each other" in one_line(capsys)


def test_overwrite_clears_the_whole_run(store, tmp_path, capsys):
    run = tmp_path / "run"
    train(store, run, config=cfg("train.logger=tensorboard"))
    (run / "checkpoints" / "stray.pt").write_bytes(b"x")
    (run / "metrics.jsonl").write_text((run / "metrics.jsonl").read_text() * 2)
    assert (run / "tensorboard").is_dir()
    assert cli(store, run, "--overwrite") == 0
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["epoch_0001.pt", "latest"]
    assert not (run / "tensorboard").exists()  # the new run has logger none: no events of the old run are left
    assert [json.loads(x)["epoch"] for x in (run / "metrics.jsonl").read_text().splitlines()] == [1]
    assert read_marker(run)["admbench_output"] == "run"
    # the same weights as a fresh run of that config
    fresh = train(store, tmp_path / "fresh")
    a, b = load_checkpoint(run)["model"], load_checkpoint(fresh.last_checkpoint)["model"]
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_overwrite_refuses_what_is_not_a_run(store, tmp_path, capsys):
    user = tmp_path / "mine"
    user.mkdir()
    (user / "thesis.tex").write_text("precious")
    assert cli(store, user, "--overwrite") == 2
    assert "not an admbench run" in one_line(capsys)
    assert (user / "thesis.tex").read_text() == "precious"
    assert cli(store, user) == 2  # without --overwrite: choose another --out
    assert "not empty" in one_line(capsys)

    assert cli(store, store, "--overwrite") == 2  # the store itself (an input, and a store)
    line = one_line(capsys)
    assert "input" in line or "store" in line
    assert (store / "zarr.json").is_file()

    holder = tmp_path / "holder"  # a run folder that holds the training store
    holder.mkdir()
    write_marker(holder, "run")
    inner = make_fake_store(holder / "inner.zarr", frames=24)
    assert cli(inner, holder, "--overwrite") == 2
    assert "contains the input" in one_line(capsys)
    assert (inner / "zarr.json").is_file()

    other = tmp_path / "pred"
    other.mkdir()
    write_marker(other, "prediction")
    (other / "x.txt").write_text("1")
    assert cli(store, other, "--overwrite") == 2
    assert "is an admbench prediction, not a run" in one_line(capsys)


def test_a_run_killed_before_its_first_checkpoint_restarts_with_overwrite(store, tmp_path, capsys):
    run = tmp_path / "run"

    class Killed(Exception):
        pass

    def die(batch_record):
        raise Killed

    # killed during epoch 1: marker, config and an empty metrics file, no checkpoint
    with pytest.raises(Killed):
        train(store, run, on_epoch=die, config=cfg("train.keep_last=1"))
    for p in (run / "checkpoints").iterdir():
        p.unlink()
    assert read_marker(run)["admbench_output"] == "run" and not (run / "checkpoints" / "latest").exists()
    assert not (run / LOCK_FILE).exists()  # released on the way out
    with pytest.raises(RunFolderError, match="no checkpoint yet.*--overwrite"):
        train(store, run, resume=True)
    with pytest.raises(RunFolderError, match="--resume.*--overwrite"):
        train(store, run)
    res = train(store, run, overwrite=True)  # what the demo passes when its run has no checkpoint
    assert [r["epoch"] for r in res.history] == [1]


def test_resume_survives_a_torn_last_metrics_line_and_keeps_one_row_per_epoch(store, tmp_path, caplog):
    full = train(store, tmp_path / "full", config=cfg("train.epochs=2"))
    run = tmp_path / "run"
    train(store, run)
    path = run / "metrics.jsonl"
    row1 = path.read_text()
    # rows of epochs beyond the checkpoint (a lost later checkpoint), then a half-written row (a kill mid-write)
    later = json.loads(row1)
    path.write_text(row1 + json.dumps({**later, "epoch": 2}) + "\n" + json.dumps({**later, "epoch": 3}) + "\n"
                    + '{"epoch": 4, "loss": 0.12')
    with caplog.at_level(logging.WARNING):
        res = train(store, run, resume=True, epochs=2)
    messages = [r.getMessage() for r in caplog.records]
    assert sum("half-written last line" in m for m in messages) == 1
    assert any("dropped the rows of epoch(s) 2, 3" in m for m in messages)
    rows = [json.loads(x) for x in path.read_text().splitlines()]
    assert [r["epoch"] for r in rows] == [1, 2] == [r["epoch"] for r in res.history]
    assert [r["loss"] for r in rows] == [r["loss"] for r in full.history]

    # killed between a checkpoint and its row: the row comes back from the checkpoint
    path.write_text(json.dumps(rows[0]) + "\n")
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        res = train(store, run, resume=True, epochs=3)
    assert [r["epoch"] for r in res.history] == [1, 2, 3]
    assert res.history[1]["loss"] == rows[1]["loss"]
    assert any("restored from its checkpoint" in r.getMessage() for r in caplog.records)


def test_a_damaged_metrics_line_before_the_last_is_one_clear_error(store, tmp_path):
    run = tmp_path / "run"
    train(store, run)
    path = run / "metrics.jsonl"
    path.write_text("garbage\n" + path.read_text())
    with pytest.raises(AdmbenchError, match=r"metrics.jsonl: line 1 is not a metrics row"):
        train(store, run, resume=True, epochs=2)


def test_run_files_are_written_atomically(store, tmp_path, monkeypatch):
    import admbench.checkpoints.files as ckpt_module
    import admbench.train.trainer as trainer_module

    written = []
    real = trainer_module.write_text_atomic

    def spy(path, text):
        written.append(os.path.basename(path))
        return real(path, text)

    monkeypatch.setattr(trainer_module, "write_text_atomic", spy)
    monkeypatch.setattr(ckpt_module, "write_text_atomic", spy)
    import admbench.config.loader as config_module

    monkeypatch.setattr(config_module, "write_text_atomic", spy)
    train(store, tmp_path / "run")
    assert {"config.yaml", "metrics.jsonl", "latest"} <= set(written)
    assert not list((tmp_path / "run").rglob("*.tmp"))


def test_an_unwritable_out_is_one_line(store, tmp_path, capsys, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert cli(store, blocker / "run") == 2  # a file where a parent folder should be
    line = one_line(capsys)
    assert "cannot write the run folder" in line and "choose another --out" in line
    assert cli(store, blocker) == 2
    assert "is a file" in one_line(capsys)

    ro = tmp_path / "ro"
    ro.mkdir()
    import admbench.store.lock as lock_module

    real_open = os.open

    def read_only(path, flags, *args):
        if str(path).startswith(str(ro)) and flags & os.O_CREAT:
            raise OSError(errno.EROFS, "Read-only file system", str(path))
        return real_open(path, flags, *args)

    monkeypatch.setattr(lock_module.os, "open", read_only)
    assert cli(store, ro / "run") == 2
    line = one_line(capsys)
    assert "Read-only file system" in line and "not writable" in line and "Traceback" not in line


def test_a_read_only_folder_is_one_line(store, tmp_path, capsys):
    """A real read-only parent (chmod, or chattr +i as root); the simulated EROFS case is the test above."""
    from tests.read_only import make_read_only, make_writable

    ro = tmp_path / "ro"
    ro.mkdir()
    assert make_read_only(ro), "cannot make a read-only folder here (root without chattr +i)"
    try:
        assert cli(store, ro / "run") == 2
        line = one_line(capsys)
        assert "not writable" in line and "Traceback" not in line
        assert list(ro.iterdir()) == []
    finally:
        make_writable(ro)


def test_a_legacy_run_without_marker_resumes_and_gets_one(store, tmp_path):
    run = tmp_path / "run"
    train(store, run)
    (run / MARKER).unlink()
    with pytest.raises(RunFolderError, match="no admbench_output.json marker"):
        train(store, run)
    with pytest.raises(AdmbenchError, match="not an admbench run"):
        train(store, run, overwrite=True)
    train(store, run, resume=True, epochs=2)
    assert read_marker(run)["admbench_output"] == "run"


def _refused_worker(rank, world, init_file, store, run_dir, out_dir):
    import torch.distributed as dist

    dist.init_process_group("gloo", init_method=f"file://{init_file}", rank=rank, world_size=world)
    try:
        train(store, run_dir)
        message = "trained"
    except AdmbenchError as exc:
        message = str(exc)
    finally:
        dist.destroy_process_group()
    (out_dir / f"rank{rank}.txt").write_text(message)


@pytest.mark.slow
def test_under_ddp_every_rank_stops_when_rank_0_refuses_the_folder(store, tmp_path):
    import torch.multiprocessing as mp

    run = tmp_path / "run"
    train(store, run)
    mp.spawn(_refused_worker, args=(2, str(tmp_path / "init"), store, run, tmp_path), nprocs=2, join=True)
    first, second = ((tmp_path / f"rank{r}.txt").read_text() for r in (0, 1))
    assert "pass --resume to continue it or --overwrite" in first
    assert second.startswith("rank 0 refused the run folder: ") and first in second
