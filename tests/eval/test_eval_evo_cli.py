"""ATE / RPE equal what evo's own command-line tools report on the real KITTI 00 trajectories."""

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from admbench.eval import evaluate, read_kitti


def _evo(tool: str, args: list[str], tmp_path: Path) -> dict:
    """Run evo's CLI, return its saved statistics (full precision) after checking the printed rmse agrees."""
    exe = Path(sys.executable).parent / tool
    if not exe.exists():
        pytest.fail(f"{exe} not found: evo's command-line tools must be installed next to the interpreter")
    out = tmp_path / f"{tool}_{len(list(tmp_path.iterdir()))}.zip"
    env = dict(os.environ, HOME=str(tmp_path), MPLBACKEND="Agg")
    proc = subprocess.run([str(exe), *args, "--save_results", str(out), "--no_warnings"], capture_output=True,
                          text=True, env=env, check=True)
    printed = float(next(line.split()[1] for line in proc.stdout.splitlines() if line.strip().startswith("rmse")))
    with zipfile.ZipFile(out) as zf:
        stats = json.loads(zf.read("stats.json"))
    assert stats["rmse"] == pytest.approx(printed, abs=1e-6)
    return stats


def test_ate_and_rpe_match_evo_cli(real_fixtures, tmp_path):
    folder = real_fixtures / "evo_kitti00"
    gt_file, est_file = str(folder / "KITTI_00_gt.txt"), str(folder / "KITTI_00_ORB.txt")
    result = evaluate({"00": read_kitti(est_file)}, {"00": read_kitti(gt_file)}).sequences["00"]
    raw = _evo("evo_ape", ["kitti", gt_file, est_file], tmp_path)
    aligned = _evo("evo_ape", ["kitti", gt_file, est_file, "-a"], tmp_path)
    rpe_t = _evo("evo_rpe", ["kitti", gt_file, est_file], tmp_path)
    rpe_r = _evo("evo_rpe", ["kitti", gt_file, est_file, "-r", "angle_deg"], tmp_path)
    assert result.ate_raw["rmse"] == pytest.approx(raw["rmse"], abs=1e-6)
    assert result.ate_aligned["rmse"] == pytest.approx(aligned["rmse"], abs=1e-6)
    assert result.rpe["translation"]["rmse"] == pytest.approx(rpe_t["rmse"], abs=1e-6)
    assert result.rpe["rotation"]["rmse"] == pytest.approx(rpe_r["rmse"], abs=1e-6)
    assert result.ate_aligned["max"] == pytest.approx(aligned["max"], abs=1e-6)


def test_tum_estimate_with_dropped_and_jittered_stamps_is_paired_as_evo_pairs_it(real_fixtures, tmp_path):
    # Real KITTI 00 (GT with its real times.txt, ORB-SLAM2 estimate) written as TUM files; the estimate
    # loses 5 % of its poses and its stamps jitter by up to 4 ms, so pairing must go by timestamp.
    import numpy as np

    from admbench.cli.main import main
    from admbench.eval import read_tum, write_tum

    folder = real_fixtures / "evo_kitti00"
    gt = read_kitti(folder / "KITTI_00_gt.txt").poses
    est = read_kitti(folder / "KITTI_00_ORB.txt").poses
    t = np.loadtxt(folder / "KITTI_00_gt_times.txt")
    rng = np.random.default_rng(0)
    keep = np.ones(len(gt), bool)
    keep[rng.choice(np.arange(1, len(gt)), len(gt) // 20, replace=False)] = False
    t_est = t + rng.uniform(-0.004, 0.004, len(t))
    (tmp_path / "gt").mkdir()
    (tmp_path / "pred").mkdir()
    gt_file, est_file = tmp_path / "gt" / "00.txt", tmp_path / "pred" / "00.txt"
    write_tum(gt_file, gt, t)
    write_tum(est_file, est[keep], t_est[keep])

    result = evaluate({"00": read_tum(est_file)}, {"00": read_tum(gt_file)}).sequences["00"]
    assert result.matched_by == "timestamps" and result.n_poses == keep.sum()
    assert (result.unmatched_pred, result.unmatched_gt) == (0, len(gt) - keep.sum())
    raw = _evo("evo_ape", ["tum", str(gt_file), str(est_file)], tmp_path)   # both start at identity: raw = rebased
    aligned = _evo("evo_ape", ["tum", str(gt_file), str(est_file), "-a"], tmp_path)
    rpe_t = _evo("evo_rpe", ["tum", str(gt_file), str(est_file)], tmp_path)
    rpe_r = _evo("evo_rpe", ["tum", str(gt_file), str(est_file), "-r", "angle_deg"], tmp_path)
    assert result.ate_raw["rmse"] == pytest.approx(raw["rmse"], abs=1e-6)
    assert result.ate_aligned["rmse"] == pytest.approx(aligned["rmse"], abs=1e-6)
    assert result.rpe["translation"]["rmse"] == pytest.approx(rpe_t["rmse"], abs=1e-6)
    assert result.rpe["rotation"]["rmse"] == pytest.approx(rpe_r["rmse"], abs=1e-6)

    # A tighter window drops the pairs whose stamps differ by more than 1 ms, in evo and in admbench alike.
    tight = _evo("evo_ape", ["tum", str(gt_file), str(est_file), "-a", "--t_max_diff", "0.001"], tmp_path)
    out = tmp_path / "tight.json"
    assert main(["eval", str(tmp_path / "pred"), "--gt", str(tmp_path / "gt"), "--t-max-diff", "0.001",
                 "--json", str(out)]) == 0
    seq = json.loads(out.read_text())["sequences"]["00"]
    expected_pairs = int((np.abs(t_est - t)[keep] <= 0.001).sum())
    assert seq["n_poses"] == expected_pairs < keep.sum()
    assert seq["ate_aligned"]["rmse"] == pytest.approx(tight["rmse"], abs=1e-6)


def test_a_clock_offset_of_the_estimate_is_undone_as_evo_undoes_it(real_fixtures, tmp_path):
    import numpy as np

    from admbench.cli.main import main
    from admbench.eval import write_tum

    folder = real_fixtures / "evo_kitti00"
    gt = read_kitti(folder / "KITTI_00_gt.txt").poses[:1500]
    est = read_kitti(folder / "KITTI_00_ORB.txt").poses[:1500]
    t = np.loadtxt(folder / "KITTI_00_gt_times.txt")[:1500]
    (tmp_path / "gt").mkdir()
    (tmp_path / "pred").mkdir()
    gt_file, est_file = tmp_path / "gt" / "00.txt", tmp_path / "pred" / "00.txt"
    write_tum(gt_file, gt, t)
    write_tum(est_file, est[100:], t[100:] + 1000.0)   # estimate on another clock, starting 100 frames late
    expected = _evo("evo_ape", ["tum", str(gt_file), str(est_file), "-a", "--t_offset", "-1000"], tmp_path)
    out = tmp_path / "offset.json"
    assert main(["eval", str(tmp_path / "pred"), "--gt", str(tmp_path / "gt"), "--t-offset", "-1000",
                 "--json", str(out)]) == 0
    seq = json.loads(out.read_text())["sequences"]["00"]
    assert seq["n_poses"] == 1400 and seq["unmatched_gt_poses"] == 100
    assert seq["ate_aligned"]["rmse"] == pytest.approx(expected["rmse"], abs=1e-6)
    assert main(["eval", str(tmp_path / "pred"), "--gt", str(tmp_path / "gt")]) == 2   # no offset: nothing pairs
