"""`eval --save-results`: evo result zips that `evo_res` reads, with admbench's numbers; `--plot-format`."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from admbench.cli.main import main

EVO_RES = Path(sys.executable).parent / "evo_res"


@pytest.fixture
def runs(real_fixtures, tmp_path):
    """Real KITTI 00 (first 600 poses): ground truth, ORB-SLAM2 and a second estimate with a yaw drift."""
    folder = real_fixtures / "evo_kitti00"
    gt, orb = (np.loadtxt(folder / f"KITTI_00_{n}.txt", max_rows=600) for n in ("gt", "ORB"))
    (tmp_path / "gt").mkdir()
    np.savetxt(tmp_path / "gt" / "00.txt", gt)
    for name, poses in (("orb", orb), ("noisy", orb + np.random.default_rng(0).normal(0, 0.05, orb.shape) *
                                       np.tile([0, 0, 0, 1], 3))):
        (tmp_path / name).mkdir()
        np.savetxt(tmp_path / name / "00.txt", poses)
    return tmp_path


def test_result_zips_load_in_evo_res_with_admbench_numbers(runs, capsys):
    for name in ("orb", "noisy"):
        assert main(["eval", str(runs / name), "--gt", str(runs / "gt"), "--save-results", str(runs / f"res_{name}"),
                     "--json", str(runs / f"{name}.json")]) == 0
    assert "wrote 4 evo result zips" in capsys.readouterr().out
    assert sorted(p.name for p in (runs / "res_orb" / "00").iterdir()) == [
        "ape_raw.zip", "ape_se3.zip", "rpe_rot.zip", "rpe_trans.zip"]
    for metric, getter in (("ape_raw", lambda s: s["ate_raw"]["rmse"]), ("ape_se3", lambda s: s["ate_aligned"]["rmse"]),
                           ("rpe_trans", lambda s: s["rpe"]["translation"]["rmse"])):
        table = runs / f"{metric}.csv"
        proc = subprocess.run([str(EVO_RES), str(runs / "res_orb" / "00" / f"{metric}.zip"),
                               str(runs / "res_noisy" / "00" / f"{metric}.zip"), "--save_table", str(table),
                               "--no_warnings"], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        lines = table.read_text().splitlines()
        header = lines[0].split(",")
        rows = {line.split(",")[0]: dict(zip(header, line.split(","))) for line in lines[1:]}
        assert set(rows) == {"orb", "noisy"}, rows  # evo_res names each run after its prediction folder
        for name in ("orb", "noisy"):
            ours = getter(json.loads((runs / f"{name}.json").read_text())["sequences"]["00"])
            assert float(rows[name]["rmse"]) == pytest.approx(ours, rel=1e-12)


@pytest.mark.parametrize("fmt", ["pdf", "svg"])
def test_plot_format_and_error_coloured_trajectory(runs, fmt):
    out = runs / "plots"
    assert main(["eval", str(runs / "orb"), "--gt", str(runs / "gt"), "--plot", str(out), "--plot-format", fmt]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == [f"drift_by_length.{fmt}", f"trajectory_00.{fmt}", f"trajectory_error_orb_00.{fmt}"]
    head = (out / f"trajectory_error_orb_00.{fmt}").read_bytes()[:200]
    assert (head.startswith(b"%PDF") if fmt == "pdf"
            else b"<svg" in (out / f"trajectory_error_orb_00.{fmt}").read_bytes())


def test_unknown_plot_format_is_one_line_error(runs, capsys):
    assert main(["eval", str(runs / "orb"), "--gt", str(runs / "gt"), "--plot", str(runs / "p"),
                 "--plot-format", "jpeg"]) == 2
    assert "plot format must be one of png, pdf, svg" in capsys.readouterr().err
