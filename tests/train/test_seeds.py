"""`admbench train --seeds`: one ordinary run per seed in a seed set, resumable, with the aggregate."""

import json

import pytest
import torch

from admbench.checkpoints.files import load_checkpoint
from admbench.cli.main import main
from admbench.config import load_sections
from admbench.errors import AdmbenchError
from admbench.ownership import read_marker
from admbench.seed_sets import read_seed_set, seed_folders
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training
from admbench.train.run_folder import folder_lock
from admbench.train.seeds import train_seeds
from tests.train.fake_store import make_fake_store
from tests.train.test_run_folders import FAST, one_line


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("s") / "fake.zarr", frames=24)


def cfg(*extra):
    return load_sections("tiny", FAST + ["train.epochs=1"] + list(extra))


def cli(store, run, *extra):
    args = ["train", "tiny", "--store", str(store), "--out", str(run), "--quiet", "--epochs", "1"]
    for s in FAST:
        args += ["--set", s]
    return main(args + list(extra))


def test_cli_seeds_train_one_ordinary_run_per_seed_with_the_aggregate(store, tmp_path, capsys):
    root = tmp_path / "set"
    assert cli(store, root, "--seeds", "0,2") == 0
    out = capsys.readouterr().out
    assert read_marker(root)["admbench_output"] == "seed-set"
    record = read_seed_set(root)
    assert record["seeds"] == [0, 2] and record["complete"] == [0, 2] and record["config"] == "tiny"
    assert seed_folders(root) == {0: root / "seed-0", 2: root / "seed-2"}
    for seed in (0, 2):
        run = root / f"seed-{seed}"
        assert read_marker(run)["admbench_output"] == "run"
        assert load_checkpoint(run)["config"]["train"]["seed"] == seed
        last = record["results"][str(seed)]["last"]
        assert last["epoch"] == 1 and "val/ate_raw_m" in last and "loss" in last
    agg = record["aggregate"]
    assert agg["loss"]["n"] == 2 and agg["val/ate_raw_m"]["n"] == 2
    losses = [record["results"][s]["last"]["loss"] for s in ("0", "2")]
    assert agg["loss"]["min"] == min(losses) and agg["loss"]["max"] == max(losses)
    assert losses[0] != losses[1]  # the seeds really differ
    assert "seed 0: epoch 1, loss" in out and "seed 2: epoch 1, loss" in out
    assert [line for line in out.splitlines() if line.startswith("loss: ") and " ± " in line and "n=2" in line]
    assert [line for line in out.splitlines() if line.startswith("val/ate_raw_m: ")]

    # each seed's run is the ordinary run of that seed, bit for bit
    plain = run_training(load_sections("tiny", FAST + ["train.epochs=1", "train.seed=2"]),
                         TrainingRequest(tmp_path / "plain", stores=[store], progress=False))
    a, b = load_checkpoint(root / "seed-2")["model"], load_checkpoint(plain.last_checkpoint)["model"]
    assert all(torch.equal(a[k], b[k]) for k in a)

    assert cli(store, root, "--seeds", "0,2") == 2  # again without --resume / --overwrite
    line = one_line(capsys)
    assert "seed(s) 0, 2 already have runs" in line and "--resume" in line and "--overwrite" in line
    assert cli(store, root, "--seeds", "0", "--set", "train.seed=4") == 2
    assert "--seeds sets train.seed" in one_line(capsys)


class _Interrupted(Exception):
    pass


def test_interrupted_seed_set_resumes_unfinished_seeds_and_skips_finished(store, tmp_path, capsys):
    root = tmp_path / "set"
    c = cfg("train.epochs=2")
    epochs_seen = []

    def stop_in_seed_1(record):
        epochs_seen.append(record["epoch"])
        if len(epochs_seen) == 3:  # seed 0: epochs 1, 2; seed 1: epoch 1, then killed
            raise _Interrupted

    with pytest.raises(_Interrupted):
        train_seeds(c, TrainingRequest(root, stores=[store], val_sequences=[], progress=False,
                                       on_epoch=stop_in_seed_1), [0, 1, 2])
    record = read_seed_set(root)
    assert record["seeds"] == [0, 1, 2] and record["complete"] == [0]
    assert not (root / "seed-2").exists()
    with pytest.raises(AdmbenchError, match=r"seed\(s\) 1, 2 did not finish"):
        seed_folders(root)
    with pytest.raises(AdmbenchError, match="already have runs"):
        train_seeds(c, TrainingRequest(root, stores=[store], val_sequences=[], progress=False), [0, 1])

    before = (root / "seed-0" / "checkpoints" / "epoch_0002.pt").read_bytes()
    result = train_seeds(c, TrainingRequest(root, stores=[store], val_sequences=[], progress=False, resume=True),
                         [0, 1])
    assert result["skipped"] == [0] and result["trained"] == [1]
    assert result["complete"] == [0, 1] and result["aggregate"]["loss"]["n"] == 2
    assert result["seeds"] == [0, 1, 2]  # seed 2, asked for before, is still listed as not finished
    assert (root / "seed-0" / "checkpoints" / "epoch_0002.pt").read_bytes() == before
    rows = (root / "seed-1" / "metrics.jsonl").read_text().splitlines()
    assert [json.loads(r)["epoch"] for r in rows] == [1, 2]

    # resumed seed 1 equals an uninterrupted seed 1
    full = run_training(seed_cfg(c, 1), TrainingRequest(tmp_path / "full1", stores=[store], val_sequences=[],
                                                        progress=False))
    a, b = load_checkpoint(root / "seed-1")["model"], load_checkpoint(full.last_checkpoint)["model"]
    assert all(torch.equal(a[k], b[k]) for k in a)

    # --overwrite clears the whole set
    assert cli(store, root, "--seeds", "5", "--overwrite", "--val-sequences", "") == 0
    capsys.readouterr()
    assert sorted(p.name for p in root.iterdir()) == ["admbench_output.json", "seed-5", "seeds.json"]
    assert read_seed_set(root)["seeds"] == [5]


def seed_cfg(c, seed):
    return c.with_values({"train.seed": seed})


def test_seed_sets_refuse_a_held_seed_another_config_and_a_plain_run(store, tmp_path, capsys):
    root = tmp_path / "set"
    train_seeds(cfg(), TrainingRequest(root, stores=[store], val_sequences=[], progress=False, config_name="tiny"),
                [0])
    lock = folder_lock(root / "seed-1")
    lock.acquire()  # another process is training seed 1 of this set
    try:
        assert cli(store, root, "--seeds", "1", "--val-sequences", "") == 2
        assert "another training run is writing this run folder" in one_line(capsys)
        assert cli(store, root, "--seeds", "0", "--overwrite") == 2  # nothing is cleared under a live seed
        assert "another training run" in one_line(capsys)
        assert (root / "seed-0" / "checkpoints" / "latest").is_file()
    finally:
        lock.release()
    # a new seed joins a set only with the set's config
    with pytest.raises(AdmbenchError, match=r"another config.*train.lr"):
        train_seeds(cfg("train.lr=0.5"), TrainingRequest(root, stores=[store], val_sequences=[], progress=False), [3])
    joined = train_seeds(cfg(), TrainingRequest(root, stores=[store], val_sequences=[], progress=False), [3])
    # seed 1 was asked for by the command refused above (its holder trains it); 0 and 3 are finished
    assert joined["seeds"] == [0, 1, 3] and joined["complete"] == [0, 3]
    # a seed set is not a run, a run is not a seed set
    assert cli(store, root, "--resume") == 2
    assert "is a seed set" in one_line(capsys)
    run_training(cfg(), TrainingRequest(tmp_path / "plain", stores=[store], val_sequences=[], progress=False))
    assert cli(store, tmp_path / "plain", "--seeds", "0") == 2
    assert "holds a single run, not a seed set" in one_line(capsys)
    assert cli(store, tmp_path / "plain", "--seeds", "0", "--overwrite") == 2
    assert "is an admbench run, not a seed-set" in one_line(capsys)


def test_aggregate_leaves_out_and_counts_nan_and_null():
    from admbench.seed_sets import aggregate

    agg = aggregate([1.0, None, float("nan"), 3.0])   # None: a non-finite value read back from JSON (null)
    assert agg["mean"] == 2.0 and agg["min"] == 1.0 and agg["max"] == 3.0
    assert agg["n"] == 2 and agg["n_nonfinite"] == 2 and agg["std"] == pytest.approx(2 ** 0.5)
