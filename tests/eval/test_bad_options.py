"""Options and inputs outside their range are one-line errors before scoring; a narrow terminal still reads."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from admbench.cli.main import main
from admbench.eval import write_kitti
from tests.curves import curve


@pytest.fixture
def folders(tmp_path):
    gt, pred = tmp_path / "poses", tmp_path / "pred"
    write_kitti(gt / "05.txt", curve(120))
    write_kitti(pred / "05.txt", curve(120, seed=1, noise=0.05))
    return gt, pred


@pytest.mark.parametrize("args, needle", [
    (["--rpe-delta", "1000"], "--rpe-delta 1000 frames: sequence 05 has 120 poses"),
    (["--rpe-unit", "m", "--rpe-delta", "1e9"], "sequence 05's ground truth is 119.0 m long"),
    (["--rpe-unit", "m", "--rpe-delta", "nan"], "--rpe-delta in metres must be a positive finite length"),
    (["--rpe-delta", "nan"], "--rpe-delta in frames must be a positive integer"),
])
def test_an_rpe_delta_no_pair_can_meet_is_refused(folders, capsys, args, needle):
    gt, pred = folders
    code = main(["eval", str(pred), "--gt", str(gt), *args])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and "Traceback" not in err, err


def test_the_longest_delta_that_has_a_pair_scores(folders):
    gt, pred = folders
    assert main(["eval", str(pred), "--gt", str(gt), "--rpe-delta", "119"]) == 0


def test_an_absurdly_scaled_estimate_is_refused_with_its_line(folders, capsys):
    gt, pred = folders
    poses = curve(120, seed=1, noise=0.05)
    poses[40:, :3, 3] *= 1e300
    write_kitti(pred / "05.txt", poses)
    code = main(["eval", str(pred), "--gt", str(gt)])
    err = capsys.readouterr().err
    assert code == 2 and f"{pred / '05.txt'}, line 41: position" in err and "beyond the 1e+06 m" in err, err


def test_a_terminal_too_narrow_for_blocks_gets_plain_lines(folders, monkeypatch, capsys):
    gt, pred = folders
    monkeypatch.setenv("COLUMNS", "5")
    assert main(["eval", str(pred), "--gt", str(gt)]) == 0
    out = capsys.readouterr().out
    assert "admbench eval, sequence 05:" in out and "  ATE raw (m): " in out


def test_one_sequence_at_80_columns_prints_its_block_without_a_notice(folders, monkeypatch, capsys):
    gt, pred = folders
    monkeypatch.setenv("COLUMNS", "80")
    assert main(["eval", str(pred), "--gt", str(gt)]) == 0
    out = capsys.readouterr().out
    assert "wider than the terminal" not in out and "sequence 05" in out


def test_plots_do_not_depend_on_the_display_backend(folders, tmp_path):
    gt, pred = folders
    env = {**os.environ, "MPLBACKEND": "nonexistent"}
    proc = subprocess.run([sys.executable, "-m", "admbench.cli.main", "eval", str(pred), "--gt", str(gt), "--plot",
                           str(tmp_path / "plots")], env=env, capture_output=True, text=True)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert any((tmp_path / "plots").glob("*.png"))
