"""Prediction folders say when they are complete and what they were made from: the marker comes first, the
completion record last; another checkpoint's (or other sequences') predictions are never mixed into a folder;
--overwrite replaces only a prediction folder; a training seed set is predicted seed by seed."""

from __future__ import annotations

import json
import shutil

import pytest

from admbench.cli.main import main
from admbench.config import load_sections
from admbench.ownership import read_marker
from admbench.predict import folder as pf
from admbench.seed_sets import read_seed_set, write_seed_set
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """A 24-frame store (sequences a, b, c) and a training seed set of two 1-epoch runs (seeds 0 and 1)."""
    base = tmp_path_factory.mktemp("predict")
    store = make_fake_store(base / "fake.zarr", frames=24)
    seeds = base / "runs"
    for seed in (0, 1):
        cfg = load_sections("tiny", SMALL + ["train.epochs=1", f"train.seed={seed}"])
        run_training(cfg, TrainingRequest(seeds / f"seed-{seed}", stores=[store], progress=False))
    write_seed_set(seeds, [0, 1], complete=[0, 1])
    return store, seeds


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


def _predict(ckpt, store, out, *extra) -> int:
    return main(["predict", str(ckpt), str(store), "-o", str(out), "--no-plots", "--device", "cpu", *extra])


def test_record_names_checkpoint_sequences_and_frames(setup, tmp_path):
    store, runs = setup
    out = tmp_path / "pred"
    assert _predict(runs / "seed-0", store, out, "--sequences", "a,c") == 0
    assert read_marker(out)["admbench_output"] == "predictions"
    record = json.loads((out / "predict_summary.json").read_text())
    assert record["complete"] is True and record["sequences"] == ["a", "c"]
    assert record["poses"] == {"a": 24, "c": 24} and record["frames"] == 46
    ident = record["checkpoint_identity"]
    assert ident["epoch"] == 1 and len(ident["sha256"]) == 64 and ident["path"].endswith("epoch_0001.pt")
    assert record["checkpoint"].endswith("epoch_0001.pt")
    assert set(record["stores"][0]["content_hash"]) == {"a", "c"}
    assert record["sha256"] == pf.content_digests(out, ["a", "c"]) and len(record["sha256"]) == 4
    # a rerun of the same prediction into the same folder is fine
    assert _predict(runs / "seed-0", store, out, "--sequences", "a,c") == 0
    assert json.loads((out / "predict_summary.json").read_text())["sequences"] == ["a", "c"]
    # and eval scores the folder itself, with its own ground truth
    assert main(["eval", str(out), "--json", str(tmp_path / "r.json")]) == 0
    assert sorted(json.loads((tmp_path / "r.json").read_text())["sequences"]) == ["a", "c"]


def test_other_checkpoint_or_sequences_refused_unless_overwrite(setup, tmp_path, capsys):
    store, runs = setup
    out = tmp_path / "pred"
    assert _predict(runs / "seed-1", store, out, "--sequences", "b,c") == 0
    before = sorted(p.name for p in (out / "trajectories").iterdir())
    capsys.readouterr()
    # another checkpoint's b, c are in the folder: predicting a there would let eval pool them
    assert _predict(runs / "seed-0", store, out, "--sequences", "a") == 2
    err = _one_line(capsys)
    assert f"{out}: holds the predictions of" in err and "--overwrite" in err and "on b, c" in err
    assert sorted(p.name for p in (out / "trajectories").iterdir()) == before
    # the same checkpoint on other sequences is another prediction too
    assert _predict(runs / "seed-1", store, out, "--sequences", "a") == 2
    _one_line(capsys)
    assert _predict(runs / "seed-0", store, out, "--sequences", "a", "--overwrite") == 0
    assert sorted(p.name for p in (out / "trajectories").iterdir()) == ["a.txt"]
    record = json.loads((out / "predict_summary.json").read_text())
    assert record["sequences"] == ["a"] and "seed-0" in record["checkpoint"]
    assert main(["eval", str(out / "trajectories"), "--gt", str(out / "ground_truth"),
                 "--json", str(tmp_path / "r.json")]) == 0
    assert list(json.loads((tmp_path / "r.json").read_text())["sequences"]) == ["a"]


@pytest.mark.parametrize("what", ["user folder", "store", "input store", "run", "into its own run"])
def test_overwrite_refuses_what_is_not_a_prediction_folder(setup, tmp_path, capsys, what):
    store, runs = setup
    ckpt = runs / "seed-0"
    if what == "user folder":
        out = tmp_path / "mine"
        out.mkdir()
        (out / "notes.txt").write_text("keep me\n")
    elif what == "store":
        out = tmp_path / "store.zarr"
        shutil.copytree(store, out)
    elif what == "input store":
        out = store
    else:
        out = tmp_path / "run"
        shutil.copytree(runs / "seed-0", out)
        ckpt = out if what == "into its own run" else ckpt
    before = sorted((p.relative_to(out), p.stat().st_mtime_ns) for p in out.rglob("*"))
    for extra in ((), ("--overwrite",)):
        assert _predict(ckpt, store, out, *extra) == 2
        err = _one_line(capsys)
        assert str(out) in err, err
    assert sorted((p.relative_to(out), p.stat().st_mtime_ns) for p in out.rglob("*")) == before
    if what == "user folder":
        assert (out / "notes.txt").read_text() == "keep me\n"


def test_predictions_killed_midway_are_refused_by_eval(setup, tmp_path, monkeypatch, capsys):
    """Predict killed after writing the first of three sequences: the folder has its marker, no record."""
    import admbench.predict.run as run_module

    store, runs = setup
    out = tmp_path / "pred"
    calls = []
    original = run_module.write_router_weights

    def dies_on_second(path, pred):
        calls.append(pred.name)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return original(path, pred)

    monkeypatch.setattr(run_module, "write_router_weights", dies_on_second)
    with pytest.raises(KeyboardInterrupt):
        run_module.run_prediction(runs / "seed-0", [store], out, plots=False, device="cpu")
    monkeypatch.undo()
    assert read_marker(out)["admbench_output"] == "predictions"
    assert not (out / "predict_summary.json").exists()
    assert (out / "trajectories" / "a.txt").is_file()
    capsys.readouterr()
    for given in (out / "trajectories", out):
        assert main(["eval", str(given), "--gt", str(out / "ground_truth"), "--json", str(tmp_path / "r.json")]) == 2
        err = _one_line(capsys)
        assert "incomplete prediction folder" in err and "predict_summary.json" in err
    assert not (tmp_path / "r.json").exists()
    # the same command again completes the folder
    assert _predict(runs / "seed-0", store, out) == 0
    assert main(["eval", str(out), "--json", str(tmp_path / "r.json")]) == 0


def test_a_rerun_killed_before_its_record_leaves_the_folder_incomplete(setup, tmp_path, monkeypatch):
    """The record of an earlier run is removed before anything is rewritten."""
    import admbench.predict.run as run_module

    store, runs = setup
    out = tmp_path / "pred"
    assert _predict(runs / "seed-0", store, out, "--sequences", "a") == 0

    def killed(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(run_module, "predict_all", killed)
    with pytest.raises(KeyboardInterrupt):
        run_module.run_prediction(runs / "seed-0", [store], out, sequences=["a"], plots=False, device="cpu")
    assert not (out / "predict_summary.json").exists()


def test_a_training_seed_set_is_predicted_per_seed_and_scored_with_mean_and_std(setup, tmp_path, capsys):
    store, runs = setup
    out = tmp_path / "preds"
    assert _predict(runs, store, out, "--sequences", "a,c") == 0
    assert read_marker(out)["admbench_output"] == "prediction-seed-set"
    index = read_seed_set(out)
    assert index["seeds"] == [0, 1] and index["complete"] == [0, 1]
    for seed in (0, 1):
        record = json.loads((out / f"seed-{seed}" / "predict_summary.json").read_text())
        assert f"seed-{seed}" in record["checkpoint"] and record["sequences"] == ["a", "c"]
        assert read_marker(out / f"seed-{seed}")["admbench_output"] == "predictions"
    capsys.readouterr()
    res_json = tmp_path / "res.json"
    assert main(["eval", str(out), "--json", str(res_json)]) == 0
    printed = capsys.readouterr().out
    assert "±" in printed and "(2)" in printed
    res = json.loads(res_json.read_text())
    assert sorted(res["per_seed"]) == ["seed-0", "seed-1"]
    singles = []
    for seed in (0, 1):
        assert main(["eval", str(out / f"seed-{seed}"), "--json", str(tmp_path / f"{seed}.json")]) == 0
        singles.append(json.loads((tmp_path / f"{seed}.json").read_text()))
        assert res["per_seed"][f"seed-{seed}"]["sequences"] == singles[-1]["sequences"]
    ate = [s["sequences"]["c"]["ate_raw"]["rmse"] for s in singles]
    agg = res["aggregate"]["sequences"]["c"]["ate_raw_rmse_m"]
    assert agg["n"] == 2 and agg["mean"] == pytest.approx(sum(ate) / 2)
    assert agg["std"] == pytest.approx(abs(ate[0] - ate[1]) / 2 ** 0.5) and agg["min"] == min(ate)
    assert res["aggregate"]["pooled"]["ate_raw_rmse_m"]["n"] == 2
    # a rerun is fine; another seed set's (or a single run's) predictions are refused in it
    assert _predict(runs, store, out, "--sequences", "a,c") == 0
    capsys.readouterr()
    assert _predict(runs, store, out, "--sequences", "a") == 2
    assert "--overwrite" in _one_line(capsys)
    assert _predict(runs / "seed-0", store, out, "--sequences", "a") == 2
    assert "prediction-seed-set" in _one_line(capsys)


def test_unfinished_training_seed_is_named(setup, tmp_path, capsys):
    store, runs = setup
    partial = tmp_path / "runs"
    shutil.copytree(runs, partial)
    write_seed_set(partial, [0, 1], complete=[0])
    assert _predict(partial, store, tmp_path / "out") == 2
    assert "seed(s) 1 did not finish" in _one_line(capsys)
    assert not (tmp_path / "out").exists()


def test_eval_of_an_incomplete_prediction_seed_set_is_refused(setup, tmp_path, capsys):
    store, runs = setup
    out = tmp_path / "preds"
    assert _predict(runs, store, out, "--sequences", "a") == 0
    write_seed_set(out, [0, 1], complete=[0])
    capsys.readouterr()
    assert main(["eval", str(out)]) == 2
    assert "seed(s) 1 did not finish" in _one_line(capsys)
    (out / "seed-1" / pf.RECORD).unlink()
    write_seed_set(out, [0, 1], complete=[0, 1])
    assert main(["eval", str(out)]) == 2
    assert "incomplete prediction folder" in _one_line(capsys)


def test_predict_says_its_plots_and_records_the_dataset_for_eval(setup, tmp_path, capsys):
    from admbench.store import open_store

    store, runs = setup
    out = tmp_path / "pred"
    assert main(["predict", str(runs / "seed-0"), str(store), "-o", str(out), "--sequences", "a",
                 "--device", "cpu"]) == 0
    assert f"router weight plots: {out / 'router_weights'} (1 file, <seq>.png)" in capsys.readouterr().out
    record = json.loads((out / "predict_summary.json").read_text())
    assert record["stores"][0]["dataset"] == open_store(store, verify=False).attrs.get("dataset")
    assert main(["eval", str(out), "--plot", str(tmp_path / "p")]) == 0
    said = [line for line in capsys.readouterr().out.splitlines() if line.startswith("wrote ")]
    assert f"wrote {tmp_path / 'p' / 'trajectory_error_runs_seed-0_a.png'}" in said   # named after the run


def test_predict_says_each_sequence_as_it_finishes(setup, tmp_path, capsys):
    store, runs = setup
    capsys.readouterr()
    assert _predict(runs / "seed-0", store, tmp_path / "pred", "--sequences", "a,c") == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("predicted ")]
    assert [line.split(" (")[0] for line in lines] == ["predicted a", "predicted c"], lines
    assert "(2/2): 24 poses" in lines[1] and lines[1].endswith("frames/s")
