"""`eval --gt-times / --est-times`: KITTI-format files paired by time, as TUM files are (real KITTI 00)."""

import json
import shutil

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.eval import evaluate, read_kitti, read_tum, write_tum
from admbench.eval.trajectory_io import Trajectory


@pytest.fixture()
def kitti00(real_fixtures, tmp_path):
    """KITTI 00's ground truth as a KITTI file with its times.txt; the ORB-SLAM2 estimate as TUM with 5 % dropped."""
    folder = real_fixtures / "evo_kitti00"
    gt = read_kitti(folder / "KITTI_00_gt.txt").poses
    est = read_kitti(folder / "KITTI_00_ORB.txt").poses
    t = np.loadtxt(folder / "KITTI_00_gt_times.txt")
    keep = np.ones(len(gt), bool)
    keep[np.random.default_rng(0).choice(np.arange(1, len(gt)), len(gt) // 20, replace=False)] = False
    (tmp_path / "gt").mkdir()
    (tmp_path / "pred").mkdir()
    shutil.copy(folder / "KITTI_00_gt.txt", tmp_path / "gt" / "00.txt")
    shutil.copy(folder / "KITTI_00_gt_times.txt", tmp_path / "times.txt")
    write_tum(tmp_path / "pred" / "00.txt", est[keep], t[keep])
    write_tum(tmp_path / "gt_tum.txt", gt, t)
    return tmp_path, keep


def test_kitti_ground_truth_with_its_times_pairs_a_tum_estimate_by_time(kitti00, capsys):
    tmp, keep = kitti00
    assert main(["eval", str(tmp / "pred"), "--gt", str(tmp / "gt"), "--gt-times", str(tmp / "times.txt"),
                 "--json", str(tmp / "r.json")]) == 0
    got = json.loads((tmp / "r.json").read_text())["sequences"]["00"]
    gt = read_kitti(tmp / "gt" / "00.txt")
    stamped = Trajectory(gt.poses, np.loadtxt(tmp / "times.txt"), gt.path)   # what --gt-times must build
    ref = evaluate({"00": read_tum(tmp / "pred" / "00.txt")}, {"00": stamped}).sequences["00"]
    as_tum = evaluate({"00": read_tum(tmp / "pred" / "00.txt")}, {"00": read_tum(tmp / "gt_tum.txt")}).sequences["00"]
    assert as_tum.n_poses == ref.n_poses and as_tum.ate_raw["rmse"] == pytest.approx(ref.ate_raw["rmse"], rel=1e-6)
    assert got["n_poses"] == keep.sum() == ref.n_poses
    assert got["ate_raw"]["rmse"] == pytest.approx(ref.ate_raw["rmse"], rel=1e-12)
    assert got["matched_by"] == "timestamps" and got["unmatched_gt_poses"] == len(keep) - keep.sum()
    assert got["kitti_drift"]["t_rel_percent"] == pytest.approx(ref.drift.t_rel_percent, rel=1e-12)
    # without the times the counts differ and pairing by line is refused, as before
    assert main(["eval", str(tmp / "pred"), "--gt", str(tmp / "gt")]) == 2


def test_bad_times_are_one_line_naming_the_file(kitti00, capsys):
    tmp, _ = kitti00
    lines = (tmp / "times.txt").read_text().splitlines()
    (tmp / "short.txt").write_text("\n".join(lines[:-3]) + "\n")
    capsys.readouterr()
    assert main(["eval", str(tmp / "pred"), "--gt", str(tmp / "gt"), "--gt-times", str(tmp / "short.txt")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "short.txt" in err[0] and f"{len(lines) - 3} times for {len(lines)} poses" in err[0]
    assert main(["eval", str(tmp / "pred"), "--gt", str(tmp / "gt"), "--est-times", str(tmp / "times.txt")]) == 2
    assert "already has timestamps" in capsys.readouterr().err
    (tmp / "back.txt").write_text("0.0\n0.2\n0.1\n")
    assert main(["eval", str(tmp / "pred"), "--gt", str(tmp / "gt"), "--gt-times", str(tmp / "back.txt")]) == 2
    assert "not strictly increasing" in capsys.readouterr().err
