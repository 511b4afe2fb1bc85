"""Mid-epoch checkpoints (`train.checkpoint_every`, Ctrl-C) resume bit-identically to an uninterrupted run.

Run A trains 2 epochs straight through; run B checkpoints every 3 steps, gets a real SIGINT (Python's Ctrl-C) after
a step in the middle of epoch 2, and is resumed: B's final weights equal A's tensor for tensor and every epoch's
logged loss terms and router means are equal. Augmentation is on, so the resumed epoch must also reproduce each
window's augmentation draws, and the LiDAR branch's BatchNorm running statistics are compared too.
"""

from __future__ import annotations

import json
import logging
import os
import signal

import pytest
import torch

import admbench.train.trainer as trainer
from admbench.checkpoints.files import load_checkpoint
from admbench.cli.main import main
from admbench.config import load_sections
from admbench.config.train import TrainConfig, checkpoint_interval
from admbench.errors import ConfigError
from admbench.train.mid_epoch import MID_EPOCH, CheckpointClock
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training
from admbench.train.step_tally import StepTally
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL

SETS = SMALL + ["train.batch_size=2", "train.logger=none", "data.augment.imu_noise=0.05",
                "data.augment.sensor_dropout=0.3"]
EPOCHS = 2
STEPS = 10   # per epoch: 2 training sequences of 24 frames, 10 windows each (window 4, stride 2), batches of 2


@pytest.fixture(autouse=True)
def python_ctrl_c_handler():
    """Python's own SIGINT handler, as in a command started from a terminal: a test runner's worker process may
    ignore SIGINT (pytest-xdist's do), and the trainer rightly leaves an ignoring process alone."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("mid") / "s.zarr", frames=24,
                           sequences={"a": "train", "b": "train"})


def _cfg(*extra):
    return load_sections("tiny", SETS + [f"train.epochs={EPOCHS}", *extra])


def _train(store, run, *extra, **kw):
    return run_training(_cfg(*extra), TrainingRequest(run, stores=[store], val_sequences=[], progress=False, **kw))


@pytest.fixture(scope="module")
def uninterrupted(store, tmp_path_factory):
    run = tmp_path_factory.mktemp("a") / "run"
    res = _train(store, run)
    assert res.history[-1]["step"] == EPOCHS * STEPS
    return load_checkpoint(run / "checkpoints" / f"epoch_{EPOCHS:04d}.pt"), _rows(run)


def _rows(run):
    """Every logged number of every epoch but the timings."""
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    return [{k: v for k, v in r.items() if k not in ("samples_per_s", "epoch_seconds")} for r in rows]


def _ctrl_c_after(monkeypatch, step):
    """A real SIGINT during global step ``step`` (0-based), as a terminal's Ctrl-C would send it."""
    class Tally(StepTally):
        def add(self, at, losses, out):
            super().add(at, losses, out)
            if at == step:
                os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(trainer, "StepTally", Tally)


def _assert_same(run, uninterrupted):
    ckpt, rows = uninterrupted
    model, got = ckpt["model"], load_checkpoint(run / "checkpoints" / f"epoch_{EPOCHS:04d}.pt")
    assert got["model"].keys() == model.keys()
    differ = [k for k in model if not torch.equal(got["model"][k], model[k])]
    assert not differ, differ
    # torch's RNG ends where the uninterrupted run's does (numpy's and Python's are not seeded by a run)
    assert torch.equal(got["rng"]["torch"], ckpt["rng"]["torch"])
    assert _rows(run) == rows
    assert (run / "checkpoints" / "latest").read_text().strip() == f"epoch_{EPOCHS:04d}.pt"
    assert not (run / "checkpoints" / MID_EPOCH).exists()


def test_ctrl_c_mid_epoch_then_resume_is_bit_identical(store, tmp_path, monkeypatch, uninterrupted, caplog):
    run = tmp_path / "b"
    _ctrl_c_after(monkeypatch, STEPS + 3)   # the 4th step of epoch 2
    with caplog.at_level(logging.WARNING), pytest.raises(KeyboardInterrupt):
        _train(store, run, "train.checkpoint_every=3")
    saved = load_checkpoint(run)
    assert saved["path"].endswith(MID_EPOCH)
    assert (saved["epoch"], saved["step"], saved["extra"]["mid_epoch"]["batches"]) == (1, STEPS + 4, 4)
    said = [r.getMessage() for r in caplog.records if "interrupted: saved" in r.getMessage()]
    assert said and MID_EPOCH in said[0] and "epoch 2, 4 of 10 steps" in said[0] and "--resume" in said[0]
    assert len(_rows(run)) == 1
    monkeypatch.setattr(trainer, "StepTally", StepTally)
    res = _train(store, run, "train.checkpoint_every=3", resume=True)
    assert [r["epoch"] for r in res.history] == [1, 2]
    _assert_same(run, uninterrupted)


def test_ctrl_c_during_a_checkpoint_write_keeps_the_previous_one(store, tmp_path, monkeypatch, uninterrupted):
    run = tmp_path / "c"
    real_save = torch.save
    writes = []

    def save(obj, f, *args, **kwargs):   # the second mid-epoch write is cut short by a Ctrl-C
        if str(f).endswith(MID_EPOCH + ".tmp"):
            writes.append(f)
            if len(writes) == 2:
                with open(f, "wb") as fh:
                    fh.write(b"PK\x03\x04 half a checkpoint")
                raise KeyboardInterrupt
        return real_save(obj, f, *args, **kwargs)

    monkeypatch.setattr(torch, "save", save)
    with pytest.raises(KeyboardInterrupt):
        _train(store, run, "train.checkpoint_every=4")   # mid-epoch after steps 4 and 8; the second one is cut
    monkeypatch.setattr(torch, "save", real_save)
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["latest", MID_EPOCH]
    kept = load_checkpoint(run)
    assert (kept["epoch"], kept["extra"]["mid_epoch"]["batches"]) == (0, 4)   # the first one, whole
    _train(store, run, "train.checkpoint_every=4", resume=True)
    _assert_same(run, uninterrupted)


def test_ctrl_c_after_the_steps_of_an_epoch_stops_at_its_checkpoint(store, tmp_path, uninterrupted):
    run = tmp_path / "e"

    def ctrl_c(record):   # after the epoch's checkpoint, where its validation would be
        os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        _train(store, run, on_epoch=ctrl_c)
    assert (run / "checkpoints" / "latest").read_text().strip() == "epoch_0001.pt"
    assert not (run / "checkpoints" / MID_EPOCH).exists() and len(_rows(run)) == 1
    _train(store, run, resume=True)
    _assert_same(run, uninterrupted)


def _cli(store, run, *extra):
    args = ["train", "tiny", "--store", str(store), "--out", str(run), "--quiet", "--val-sequences", "",
            "--epochs", str(EPOCHS)]
    for s in SETS:
        args += ["--set", s]
    return main(args + list(extra))


def test_the_same_command_after_ctrl_c_resumes_the_run(store, tmp_path, monkeypatch, uninterrupted, capsys):
    run = tmp_path / "d"
    _ctrl_c_after(monkeypatch, 6)   # epoch 1; no checkpoint_every: Ctrl-C saves all the same
    assert _cli(store, run) == 130
    assert "interrupted" in capsys.readouterr().err
    assert load_checkpoint(run)["extra"]["mid_epoch"]["batches"] == 7
    # another config (or other data) is not the run this command started
    assert _cli(store, run, "--set", "train.lr=0.002") == 2
    assert "--resume" in capsys.readouterr().err
    monkeypatch.setattr(trainer, "StepTally", StepTally)
    assert _cli(store, run) == 0
    _assert_same(run, uninterrupted)
    capsys.readouterr()
    assert _cli(store, run) == 2   # a finished run still needs --resume or --overwrite
    assert "pass --resume to continue it or --overwrite" in capsys.readouterr().err


def test_checkpoint_every_takes_steps_or_a_time_and_refuses_anything_else():
    assert checkpoint_interval(None) is None
    assert checkpoint_interval(200) == ("steps", 200.0)
    assert checkpoint_interval("200") == ("steps", 200.0)
    assert checkpoint_interval("30s") == ("seconds", 30.0)
    assert checkpoint_interval("10m") == ("seconds", 600.0)
    assert checkpoint_interval("1.5h") == ("seconds", 5400.0)
    assert TrainConfig(checkpoint_every="10m").checkpoint_every == "10m"
    assert load_sections("tiny", ["train.checkpoint_every=10m"]).train.checkpoint_every == "10m"
    assert load_sections("tiny", ["train.checkpoint_every=50"]).train.checkpoint_every == 50
    assert load_sections("tiny").train.checkpoint_every is None
    for bad in (0, -5, True, 1.5, "10 minutes", "0s", "m", "", "10d"):
        with pytest.raises(ConfigError, match="train.checkpoint_every"):
            TrainConfig(checkpoint_every=bad)
    with pytest.raises(ConfigError, match="train.checkpoint_every"):
        load_sections("tiny", ["train.checkpoint_every=ten"])


def test_a_time_interval_counts_from_the_last_checkpoint(monkeypatch):
    import admbench.train.mid_epoch as mid_epoch

    now = [100.0]
    monkeypatch.setattr(mid_epoch.time, "monotonic", lambda: now[0])
    clock = CheckpointClock(checkpoint_interval("30s"))
    now[0] = 129.0
    assert not clock.due(1)
    now[0] = 130.0
    assert clock.due(2)
    clock.reset()
    assert not clock.due(3)
    steps = CheckpointClock(checkpoint_interval(3))
    assert [s for s in range(1, 10) if steps.due(s)] == [3, 6, 9]
    assert not any(CheckpointClock(None).due(s) for s in range(1, 10))


class _Stop(Exception):
    pass


def _ddp_worker(rank, world, init_file, store, run_dir, stop_at, resume):
    import torch.distributed as dist

    dist.init_process_group("gloo", init_method=f"file://{init_file}", rank=rank, world_size=world)
    torch.set_num_threads(1)
    if stop_at is not None:   # every process stops after the same step, as a crash of the job would
        class Tally(StepTally):
            def add(self, at, losses, out):
                super().add(at, losses, out)
                if at == stop_at:
                    raise _Stop

        trainer.StepTally = Tally
    try:
        run_training(load_sections("tiny", DDP_SETS), TrainingRequest(run_dir, stores=[store], val_sequences=[],
                                                                    progress=False, resume=resume))
    except _Stop:
        pass
    finally:
        dist.destroy_process_group()


DDP_SETS = SMALL + ["model.sensors=[imu]", "train.epochs=2", "train.batch_size=4", "train.logger=none",
                    "loss.lambda_bal=0.0", "data.augment.imu_noise=0.05", "train.checkpoint_every=2"]


@pytest.mark.slow
def test_under_ddp_a_mid_epoch_checkpoint_resumes_each_process_where_it_was(store, tmp_path):
    """2 gloo processes: each gets its own running sums back. Close, not bitwise, as any DDP resume (also at an
    epoch boundary): the loss's learned weights (s_t, s_r) are per process and only rank 0's are saved."""
    import torch.multiprocessing as mp

    def spawn(run, name, stop_at=None, resume=False):
        mp.spawn(_ddp_worker, args=(2, str(tmp_path / name), store, run, stop_at, resume), nprocs=2, join=True)

    spawn(tmp_path / "full", "i1")
    spawn(tmp_path / "cut", "i2", stop_at=7)   # epoch 2 (5 steps an epoch), after its checkpoint at step 6
    saved = load_checkpoint(tmp_path / "cut")
    assert saved["extra"]["mid_epoch"]["batches"] == 1 and len(saved["extra"]["mid_epoch"]["ranks"]) == 2
    spawn(tmp_path / "cut", "i3", resume=True)
    a = load_checkpoint(tmp_path / "full" / "checkpoints" / "epoch_0002.pt")["model"]
    b = load_checkpoint(tmp_path / "cut" / "checkpoints" / "epoch_0002.pt")["model"]
    assert max(float((a[k] - b[k]).abs().max()) for k in a) < 1e-4
    cut, full = _rows(tmp_path / "cut"), _rows(tmp_path / "full")
    assert [r["step"] for r in cut] == [r["step"] for r in full] == [5, 10]
    assert [r["loss"] for r in cut] == pytest.approx([r["loss"] for r in full], rel=1e-4)
