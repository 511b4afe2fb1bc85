"""What `eval` accepts: complete `admbench predict` folders (checked against their completion record), plain
trajectory folders of other tools as before, several runs at once (per run and mean ± std (n)); outputs that
are written complete or not at all (`--save-results`), and an unwritable `--json` as one line."""

from __future__ import annotations

import json
import os
import shutil
import stat

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.eval import write_kitti
from admbench.predict import folder as pf
from admbench.seed_sets import write_seed_set
from tests.curves import curve as _curve

SEQS = {"05": 300, "07": 150, "10": 200}


def make_prediction_folder(out, seed: int = 1, sequences=tuple(SEQS), record: bool = True):
    """A prediction folder as `admbench predict` lays it out (marker first, record last)."""
    request = {"checkpoint": {"path": f"run-{seed}/epoch_0001.pt", "epoch": 1, "sha256": f"{seed:064d}"},
               "sequences": list(sequences), "identity": {"checkpoint_sha256": f"{seed:064d}",
                                                          "sequences": list(sequences)}}
    pf.prepare(out, request)
    for k, seq in enumerate(sequences):
        write_kitti(out / "trajectories" / f"{seq}.txt", _curve(SEQS[seq], seed=seed + k, noise=0.05 * (1 + seed)))
        write_kitti(out / "ground_truth" / f"{seq}.txt", _curve(SEQS[seq]))
    if record:
        pf.write_record(out, {"checkpoint": request["checkpoint"]["path"], "checkpoint_identity": request["checkpoint"],
                              "sequences": list(sequences), "poses": {s: SEQS[s] for s in sequences},
                              "frames": sum(SEQS[s] - 1 for s in sequences),
                              "sha256": pf.content_digests(out, list(sequences))})
    return out


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


def test_complete_prediction_folder_scores_with_its_own_ground_truth(tmp_path):
    out = make_prediction_folder(tmp_path / "pred")
    for given in (out, out / "trajectories"):
        res = tmp_path / "r.json"
        assert main(["eval", str(given), "--json", str(res)]) == 0
        assert sorted(json.loads(res.read_text())["sequences"]) == ["05", "07", "10"]
    assert main(["eval", str(out), "-s", "07", "--json", str(res)]) == 0
    assert list(json.loads(res.read_text())["sequences"]) == ["07"]


def test_missing_record_is_refused_naming_the_folder(tmp_path, capsys):
    """predict killed after its first sequence: today's eval scored that one and exited 0."""
    out = make_prediction_folder(tmp_path / "pred", sequences=("05",), record=False)
    for given in (out / "trajectories", out):
        assert main(["eval", str(given), "--gt", str(out / "ground_truth"), "--json", str(tmp_path / "r.json")]) == 2
        err = _one_line(capsys)
        assert f"{out}: incomplete prediction folder" in err and "predict_summary.json" in err
    assert not (tmp_path / "r.json").exists()


def test_files_other_than_the_record_lists_are_refused(tmp_path, capsys):
    out = make_prediction_folder(tmp_path / "pred", sequences=("05", "07"))
    write_kitti(out / "trajectories" / "10.txt", _curve(200, seed=9))     # left by another checkpoint's run
    assert main(["eval", str(out / "trajectories"), "--gt", str(out / "ground_truth")]) == 2
    err = _one_line(capsys)
    assert "does not match its completion record" in err and "not predicted by its run: 10" in err
    (out / "trajectories" / "10.txt").unlink()
    (out / "trajectories" / "07.txt").unlink()
    assert main(["eval", str(out)]) == 2
    err = _one_line(capsys)
    assert "missing 07" in err and "not predicted" not in err
    shutil.copy(out / "ground_truth" / "07.txt", out / "trajectories" / "07.txt")
    lines = (out / "trajectories" / "05.txt").read_text().splitlines()
    (out / "trajectories" / "05.txt").write_text("\n".join(lines[:-5]) + "\n")
    assert main(["eval", str(out)]) == 2
    assert "05.txt: differs from the file its completion record" in _one_line(capsys)   # its hash, first
    record = json.loads((out / "predict_summary.json").read_text())
    del record["sha256"]
    (out / "predict_summary.json").write_text(json.dumps(record))
    assert main(["eval", str(out), "--trust-unhashed"]) == 2
    assert "295 poses, its completion record" in _one_line(capsys)   # the pose count, without hashes


def test_sequences_not_in_the_record_are_named(tmp_path, capsys):
    out = make_prediction_folder(tmp_path / "pred", sequences=("05",))
    assert main(["eval", str(out), "-s", "05,07"]) == 2
    assert "sequence(s) 07 not predicted in this folder (it holds 05)" in _one_line(capsys)


def test_folders_of_other_tools_evaluate_as_before(tmp_path, real_fixtures):
    """No admbench marker at all: the ORB-SLAM2 estimate, a KISS-ICP baseline folder, a folder holding a stray
    predict_summary.json: scored from their files, as always."""
    kitti = real_fixtures / "evo_kitti00"
    orb, gt = tmp_path / "orb", tmp_path / "gt"
    orb.mkdir()
    gt.mkdir()
    shutil.copy(kitti / "KITTI_00_ORB.txt", orb / "00.txt")
    shutil.copy(kitti / "KITTI_00_gt.txt", gt / "00.txt")
    (orb / "predict_summary.json").write_text("{}")
    res = tmp_path / "orb.json"
    assert main(["eval", str(orb), "--gt", str(gt), "--json", str(res)]) == 0
    drift = json.loads(res.read_text())["sequences"]["00"]["kitti_drift"]
    assert drift["segments"] == 3283 and drift["t_rel_percent"] == pytest.approx(0.699734, rel=1e-5)
    kiss = tmp_path / "kiss"          # `admbench baseline kiss-icp` output layout
    for sub in ("trajectories", "ground_truth"):
        (kiss / sub).mkdir(parents=True)
    shutil.copy(kitti / "KITTI_00_ORB.txt", kiss / "trajectories" / "00.txt")
    shutil.copy(kitti / "KITTI_00_gt.txt", kiss / "ground_truth" / "00.txt")
    (kiss / "config.yaml").write_text("kiss_icp_version: x\n")
    assert main(["eval", str(kiss / "trajectories"), "--gt", str(kiss / "ground_truth"), "--json", str(res)]) == 0
    assert json.loads(res.read_text())["sequences"]["00"]["kitti_drift"]["segments"] == 3283


def test_several_folders_per_run_and_aggregate(tmp_path, capsys):
    runs = [make_prediction_folder(tmp_path / f"p{s}", seed=s) for s in (1, 2, 3)]
    plain = tmp_path / "plain"
    shutil.copytree(runs[2] / "trajectories", plain)
    singles = []
    for r in runs:
        assert main(["eval", str(r), "--json", str(tmp_path / "one.json")]) == 0
        singles.append(json.loads((tmp_path / "one.json").read_text()))
    capsys.readouterr()
    res = tmp_path / "all.json"
    assert main(["eval", str(runs[0]), str(runs[1] / "trajectories"), str(plain), "--gt", str(runs[0] / "ground_truth"),
                 "--runs",
                 "--json", str(res)]) == 0
    printed = capsys.readouterr().out
    assert "mean ± std (n)" in printed and "(3)" in printed
    doc = json.loads(res.read_text())
    assert doc["runs"] == ["p1", "p2", "plain"]
    assert [doc["per_seed"][k]["sequences"] for k in doc["runs"]] == [s["sequences"] for s in singles]
    for seq in SEQS:
        vals = [s["sequences"][seq]["kitti_drift"]["t_rel_percent"] for s in singles]
        agg = doc["aggregate"]["sequences"][seq]["t_rel_percent"]
        assert agg["mean"] == pytest.approx(np.mean(vals), rel=1e-12)
        assert agg["std"] == pytest.approx(np.std(vals, ddof=1), rel=1e-12)
        assert (agg["min"], agg["max"], agg["n"]) == (min(vals), max(vals), 3)
    pooled = [s["pooled"]["kitti_drift"]["t_rel_percent"] for s in singles]
    assert doc["aggregate"]["pooled"]["t_rel_percent"]["mean"] == pytest.approx(np.mean(pooled), rel=1e-12)
    assert doc["params"] == singles[0]["params"]


def test_runs_with_different_sequences_are_refused(tmp_path, capsys):
    a = make_prediction_folder(tmp_path / "a", seed=1)
    b = make_prediction_folder(tmp_path / "b", seed=2, sequences=("05", "07"))
    assert main(["eval", str(a), str(b)]) == 2
    assert "lacks 10" in _one_line(capsys)


def test_a_prediction_seed_set_is_aggregated(tmp_path, capsys):
    root = tmp_path / "preds"
    pf.prepare(root, {"identity": {"seeds": [0, 1]}, "seeds": [0, 1]}, kind=pf.SET_KIND)
    for s in (0, 1):
        make_prediction_folder(root / f"seed-{s}", seed=s + 1)
    write_seed_set(root, [0, 1], complete=[0, 1])
    res = tmp_path / "r.json"
    assert main(["eval", str(root), "--json", str(res)]) == 0
    doc = json.loads(res.read_text())
    assert sorted(doc["per_seed"]) == ["seed-0", "seed-1"] and doc["aggregate"]["pooled"]["t_rel_percent"]["n"] == 2
    write_seed_set(root, [1], complete=[1])           # a seed set of one seed is still reported per seed
    assert main(["eval", str(root), "--json", str(res)]) == 0
    doc = json.loads(res.read_text())
    assert list(doc["per_seed"]) == ["seed-1"] and doc["aggregate"]["pooled"]["t_rel_percent"]["std"] == 0.0
    write_seed_set(root, [0, 1], complete=[1])
    capsys.readouterr()
    assert main(["eval", str(root)]) == 2
    assert "seed(s) 0 did not finish" in _one_line(capsys)


def test_save_results_appear_complete_or_not_at_all(tmp_path, monkeypatch, capsys):
    from admbench.eval import evo_results

    out = make_prediction_folder(tmp_path / "pred")
    target = tmp_path / "zips"
    original, calls = evo_results._save, []

    def killed_after_three(result, path):
        calls.append(path)
        if len(calls) > 3:
            raise KeyboardInterrupt
        return original(result, path)

    monkeypatch.setattr(evo_results, "_save", killed_after_three)
    assert main(["eval", str(out), "--save-results", str(target)]) == 130     # Ctrl-C while writing the zips
    assert len(calls) == 4
    monkeypatch.undo()
    assert not target.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["pred"]
    assert main(["eval", str(out), "--save-results", str(target)]) == 0
    assert sorted(p.name for p in target.iterdir()) == ["05", "07", "10", "admbench_output.json"]
    assert len(list(target.rglob("*.zip"))) == 12
    # a later eval replaces its own results (fewer sequences: nothing stale is left)
    assert main(["eval", str(out), "-s", "07", "--save-results", str(target)]) == 0
    assert sorted(p.name for p in target.iterdir()) == ["07", "admbench_output.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pred", "zips"]
    # a folder eval did not write is refused before any work
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep\n")
    capsys.readouterr()
    assert main(["eval", str(out), "--save-results", str(mine), "--json", str(tmp_path / "r.json")]) == 2
    assert str(mine) in _one_line(capsys)
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"] and not (tmp_path / "r.json").exists()


def test_several_runs_save_results_per_run(tmp_path):
    a, b = (make_prediction_folder(tmp_path / n, seed=s) for n, s in (("a", 1), ("b", 2)))
    assert main(["eval", str(a), str(b), "--save-results", str(tmp_path / "zips")]) == 0
    assert sorted(p.name for p in (tmp_path / "zips").iterdir()) == ["a", "admbench_output.json", "b"]
    assert len(list((tmp_path / "zips" / "b").rglob("*.zip"))) == 12


def test_read_only_json_target_is_one_line(tmp_path, capsys):
    out = make_prediction_folder(tmp_path / "pred", sequences=("07",))
    target = tmp_path / "results.json"
    target.write_text("{}\n")
    target.chmod(stat.S_IRUSR | stat.S_IRGRP | stat.S_IROTH)
    try:
        assert main(["eval", str(out), "--json", str(target)]) == 2
        err = _one_line(capsys)
        assert f"--json {target}: the file is read-only" in err
        assert target.read_text() == "{}\n"
    finally:
        os.chmod(target, 0o644)
    assert main(["eval", str(out), "--json", str(tmp_path)]) == 2
    assert "is a folder" in _one_line(capsys)


def test_a_training_run_given_as_predictions_is_named(tmp_path, capsys):
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    assert main(["eval", str(run), "--gt", str(tmp_path)]) == 2
    assert "is a training run, not predictions" in _one_line(capsys)


def _with_record(out, **changes):
    record = json.loads((out / pf.RECORD).read_text())
    record.update(changes)
    (out / pf.RECORD).write_text(json.dumps(record))


@pytest.mark.parametrize("which", ["trajectories", "ground_truth"])
def test_a_file_changed_after_prediction_is_refused_by_its_hash(tmp_path, capsys, which):
    out = make_prediction_folder(tmp_path / "pred", sequences=("05",))
    _with_record(out, sha256=pf.content_digests(out, ["05"]))
    assert main(["eval", str(out)]) == 0
    path = out / which / "05.txt"
    lines = path.read_text().splitlines()
    lines[3], lines[4] = lines[4], lines[3]          # the same pose count, other poses
    path.write_text("\n".join(lines) + "\n")
    capsys.readouterr()
    assert main(["eval", str(out), "--json", str(tmp_path / "r.json")]) == 2
    assert f"{path}: differs from the file its completion record" in _one_line(capsys)
    assert not (tmp_path / "r.json").exists()


@pytest.mark.parametrize("poses", [{"05": float("nan")}, {"05": float("inf")}, [300], {"05": "300"}, {"05": -1},
                                   {"05": 300.5}])
def test_a_damaged_pose_count_in_the_record_is_one_line(tmp_path, capsys, poses):
    out = make_prediction_folder(tmp_path / "pred", sequences=("05",))
    _with_record(out, poses=poses)
    assert main(["eval", str(out)]) == 2
    assert f"{out / pf.RECORD}: damaged completion record (poses" in _one_line(capsys)


def test_a_damaged_marker_beside_an_admbench_record_is_named(tmp_path, capsys):
    out = make_prediction_folder(tmp_path / "pred", sequences=("05",))
    for marker in ("{damaged", json.dumps({"admbench_output": "predictionz"})):
        (out / "admbench_output.json").write_text(marker)
        for given in (out, out / "trajectories"):
            assert main(["eval", str(given), "--gt", str(out / "ground_truth")]) == 2
            assert f"{out / 'admbench_output.json'}: missing or damaged" in _one_line(capsys)


def test_a_record_without_file_hashes_is_refused_unless_trusted(tmp_path, capsys):
    """An admbench prediction whose record lost its hashes cannot be verified: refused, or scored when trusted."""
    import json

    out = make_prediction_folder(tmp_path / "p")
    record = json.loads((out / "predict_summary.json").read_text())
    del record["sha256"]
    (out / "predict_summary.json").write_text(json.dumps(record))
    assert main(["eval", str(out)]) == 2
    err = capsys.readouterr().err
    assert "holds no file hashes" in err and "--trust-unhashed" in err, err
    assert main(["eval", str(out), "--trust-unhashed"]) == 0
