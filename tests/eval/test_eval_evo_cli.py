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
