"""`admbench.eval.scoring`: what `admbench eval` decides, as a library call (as evo's `ape()` next to `run(args)`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from admbench import json_io
from admbench.cli.main import main
from admbench.errors import ConfigError, InputError
from admbench.eval.scoring import EvalRequest, evaluate_folders, save_evo_results
from admbench.eval.trajectory_io import write_kitti
from tests.train.fake_store import curving_poses


def _folders(tmp_path: Path, names=("00", "01")) -> tuple[Path, Path]:
    for i, name in enumerate(names):
        poses, _, _ = curving_poses(40, seed=i)
        noisy = poses.copy()
        noisy[:, :3, 3] += np.linspace(0, 0.5, len(poses))[:, None]
        write_kitti(tmp_path / "gt" / f"{name}.txt", poses)
        write_kitti(tmp_path / "est" / f"{name}.txt", noisy)
    return tmp_path / "est", tmp_path / "gt"


def test_the_report_is_what_the_command_writes(tmp_path):
    est, gt = _folders(tmp_path)
    report = evaluate_folders(EvalRequest(predictions=(est,), gt=gt, sequences=("01",), align="sim3"))
    assert report.sequences == ["01"] and not report.multi and report.gt == gt
    result = report.results["est"]
    assert list(result.sequences) == ["01"] and result.params["align"] == "sim3"
    assert main(["eval", str(est), "--gt", str(gt), "-s", "01", "--align", "sim3", "--json",
                 str(tmp_path / "r.json")]) == 0
    assert json.loads((tmp_path / "r.json").read_text()) == json.loads(json_io.dumps(report.document()))


def test_several_runs_are_aggregated(tmp_path):
    est, gt = _folders(tmp_path)
    report = evaluate_folders(EvalRequest(predictions=(est, _copy(est, tmp_path / "other")), gt=gt, runs=True))
    assert report.multi and set(report.results) == {"est", "other"}
    assert set(report.document()["aggregate"]["sequences"]) == {"00", "01"}
    assert save_evo_results(report, tmp_path / "zips") > 0 and (tmp_path / "zips" / "other").is_dir()


def _copy(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst)
    return dst


def test_refusals_are_the_commands(tmp_path):
    est, gt = _folders(tmp_path)
    with pytest.raises(ConfigError, match="give --gt"):
        evaluate_folders(EvalRequest(predictions=(est,)))
    with pytest.raises(InputError, match="no ground truth for sequence '02'"):
        evaluate_folders(EvalRequest(predictions=(est,), gt=gt, sequences=("02",)))
    with pytest.raises(ConfigError, match="--rpe-delta in frames must be a positive integer, got 1.5"):
        evaluate_folders(EvalRequest(predictions=(est,), gt=gt, rpe_delta=1.5))


def test_several_folders_without_runs_are_methods_compared_not_averaged(tmp_path):
    """Two methods are not two seeds: without --runs no mean ± std, each method's own results side by side."""
    est, gt = _folders(tmp_path)
    report = evaluate_folders(EvalRequest(predictions=(est, _copy(est, tmp_path / "other")), gt=gt))
    assert report.compared and not report.multi
    doc = report.document()
    assert "aggregate" not in doc and doc["methods"] == ["est", "other"]
    assert doc["per_method"]["est"]["sequences"] == report.results["est"].to_dict()["sequences"]


def test_one_file_against_one_ground_truth_file_as_evo_does(tmp_path):
    """`eval est.txt --gt gt.txt`: the pair is scored whatever the names, under the ground truth's name."""
    est, gt = _folders(tmp_path)
    pair = evaluate_folders(EvalRequest(predictions=(est / "01.txt",), gt=gt / "01.txt"))
    folder = evaluate_folders(EvalRequest(predictions=(est,), gt=gt, sequences=("01",)))
    assert pair.sequences == ["01"]
    assert pair.document()["sequences"] == folder.document()["sequences"]
    renamed = _copy(est, tmp_path / "renamed")
    (renamed / "01.txt").rename(renamed / "my_estimate.txt")
    again = evaluate_folders(EvalRequest(predictions=(renamed / "my_estimate.txt",), gt=gt / "01.txt"))
    assert again.document()["sequences"] == folder.document()["sequences"]
    with pytest.raises(ConfigError, match="--gt FILE"):
        evaluate_folders(EvalRequest(predictions=(est / "01.txt",), gt=gt))


def test_eval_out_without_table_is_refused_not_ignored(tmp_path, capsys):
    est, gt = _folders(tmp_path)
    assert main(["eval", str(est), "--gt", str(gt), "-o", str(tmp_path / "t")]) == 2
    assert "--json FILE" in capsys.readouterr().err and not (tmp_path / "t").exists()
