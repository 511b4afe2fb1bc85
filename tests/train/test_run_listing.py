"""`admbench runs [DIR]` lists every run folder and seed set under a folder; `admbench runs compare A B` shows
the config keys that differ and the metrics side by side."""

from __future__ import annotations

import pytest

from admbench.cli.main import main
from admbench.train.run_listing import compare_runs, find_runs, summarise_run
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL

FAST = SMALL + ["train.logger=none", "model.sensors=[imu]"]


def _train(store, out, *extra) -> None:
    args = ["train", "tiny", "--store", str(store), "--out", str(out), "--quiet"]
    for item in FAST:
        args += ["--set", item]
    assert main(args + list(extra)) == 0


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """runs/a (2 epochs), runs/deep/b (1 epoch, lr 0.002), runs/set (seeds 0 and 1, 1 epoch) and a store in runs/."""
    root = tmp_path_factory.mktemp("listing") / "runs"
    store = make_fake_store(root / "fake.zarr", frames=24)
    _train(store, root / "a", "--epochs", "2")
    _train(store, root / "deep" / "b", "--epochs", "1", "--set", "train.lr=0.002")
    _train(store, root / "set", "--epochs", "1", "--seeds", "0,1")
    return root


def _out(capsys) -> list[str]:
    return capsys.readouterr().out.splitlines()


def test_runs_lists_every_run_and_seed_set_with_its_summary(runs, capsys, monkeypatch):
    assert main(["runs", str(runs)]) == 0
    lines = _out(capsys)
    assert lines[0].split() == ["run", "config", "sensors", "epochs", "best", "device", "wall", "time"]
    by_name = {line.split()[0]: line for line in lines[1:]}
    assert set(by_name) == {str(runs / "a"), str(runs / "deep" / "b"), str(runs / "set"), "seed-0", "seed-1"}
    a = by_name[str(runs / "a")].split()
    assert a[1:4] == ["tiny", "imu", "2/2"] and a[4] == "val/ate_raw_m" and "(epoch" in a and "cpu" in a
    assert a[-1] == "s" and float(a[-2]) > 0     # the wall time of both epochs
    assert by_name[str(runs / "deep" / "b")].split()[3] == "1/1"
    assert "(seed set: seeds 0,1; finished 0,1)" in by_name[str(runs / "set")]
    assert lines.index(by_name[str(runs / "set")]) + 1 == lines.index(by_name["seed-0"])  # its seeds follow it
    assert by_name["seed-0"].startswith("  seed-0") and "tiny" in by_name["seed-0"]
    summary = summarise_run(runs / "a")
    assert summary.best["epoch"] in (1, 2) and summary.epochs_done == 2 and summary.device == "cpu"
    monkeypatch.chdir(runs.parent)   # DIR defaults to runs/
    assert main(["runs"]) == 0 and len(_out(capsys)) == len(lines)
    assert main(["runs", "list", str(runs / "deep")]) == 0 and len(_out(capsys)) == 2


def test_compare_shows_the_config_keys_that_differ_and_the_metrics_side_by_side(runs, capsys):
    result = compare_runs(runs / "a", runs / "deep" / "b")
    assert [(k, a, b) for k, a, b in result["config"]] == [("train.epochs", 2, 1), ("train.lr", 0.001, 0.002)]
    metrics = {k: (a, b) for k, a, b in result["metrics"]}
    assert metrics["epochs"] == ("2/2", "1/1") and metrics["last epoch lr"] == (0.001, 0.002)
    assert "last epoch loss" in metrics and "last epoch val/ate_raw_m" in metrics
    assert main(["runs", "compare", str(runs / "a"), str(runs / "deep" / "b")]) == 0
    text = "\n".join(_out(capsys))
    assert "config: 2 key(s) differ" in text and "train.lr" in text and "model." not in text
    assert "last epoch loss" in text and "best value" in text
    assert main(["runs", "compare", str(runs / "set" / "seed-0"), str(runs / "set" / "seed-1")]) == 0
    assert "train.seed" in "\n".join(_out(capsys))


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


def test_what_is_not_a_run_is_one_line(runs, tmp_path, capsys):
    assert main(["runs", "compare", str(runs / "set"), str(runs / "a")]) == 2
    assert "is a seed set; compare two runs" in _one_line(capsys)
    assert main(["runs", "compare", str(runs / "fake.zarr"), str(runs / "a")]) == 2
    assert "not an admbench run folder" in _one_line(capsys)
    assert main(["runs", str(tmp_path / "missing")]) == 2
    assert "not a folder" in _one_line(capsys)
    assert main(["runs", str(tmp_path)]) == 0 and "no run folders under" in capsys.readouterr().out
    assert find_runs(runs / "fake.zarr") == []   # a store is not entered


def test_a_run_written_before_markers_is_listed_and_compared(runs, tmp_path, capsys):
    import shutil

    from admbench.ownership import MARKER

    old = tmp_path / "old" / "a"
    shutil.copytree(runs / "a", old)
    (old / MARKER).unlink()                        # as runs of earlier admbench versions are
    assert [r.path for r in find_runs(tmp_path / "old")] == [old]
    capsys.readouterr()
    assert main(["runs", "compare", str(old), str(runs / "deep" / "b")]) == 0
    assert "train.lr" in capsys.readouterr().out
    (old / "checkpoints" / "latest").unlink()      # no checkpoint: not a run
    assert find_runs(tmp_path / "old") == []
