"""The long commands as a person runs them (synth, preprocess, train, predict, eval, baseline, benchmark): at a
terminal (a pseudo-terminal, where progress bars draw) and through a pipe (a log file, a batch job, where progress
is logged as lines). Neither may print a traceback or a logging error, and both show progress; the suite itself has
no terminal, so the pseudo-terminal is the only one it sees. `demo --quick` at a terminal is the help example
`demo -o demo-quick --quick` (`tests/test_cli_examples_run.py`), which runs there, once; its pipe form is CI's
own demo run (`.ci/run`)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.terminal import BAD_OUTPUT as BAD
from tests.terminal import at_a_terminal

REPO = Path(__file__).resolve().parents[1]


def _at_a_terminal(cmd: list[str]) -> tuple[int, str]:
    return at_a_terminal(cmd, REPO)


def _through_a_pipe(cmd: list[str]) -> tuple[int, str]:
    run = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=600)
    return run.returncode, run.stdout + run.stderr


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "admbench.cli.main", *map(str, args)]


@pytest.mark.slow
@pytest.mark.parametrize("how", ["terminal", "pipe"])
def test_long_commands_show_progress_and_no_traceback(tmp_path, how):
    run = _at_a_terminal if how == "terminal" else _through_a_pipe
    raw, store, out = tmp_path / "raw", tmp_path / "kitti.zarr", tmp_path / "run"
    steps = [
        (_cli("synth", "kitti", raw, "--frames", "30", "--image-size", "64x20", "--lidar-beams", "16",
              "--lidar-columns", "256", "--workers", "1", "-s", "00,05"), "frames"),
        (_cli("preprocess", "kitti", raw / "odometry" / "dataset", "--raw", raw / "raw", "-o", store, "-j", "1",
              "--sensors", "lidar,imu", "--lidar-height", "16", "--lidar-width", "128"), "frames"),
        (_cli("train", "tiny", "--store", store, "-o", out, "--epochs", "1", "--train-sequences", "00",
              "--val-sequences", "05", "--set", "train.stride=4", "--set", "train.logger=none"),
         "epoch 1/1"),   # the bar, or the epoch's log line
        (_cli("predict", out, store, tmp_path / "pred", "-s", "05", "--no-plots"), "05"),
        (_cli("eval", tmp_path / "pred"), "t_rel"),
        (_cli("baseline", "kiss-icp", raw / "odometry" / "dataset", "-o", tmp_path / "kiss", "-s", "05"),
         "frames/s"),
        (_cli("benchmark", "robustness", "--store", store, "--runs", out, "-o", tmp_path / "bench", "-s", "05",
              "--conditions", "lidar-dropout", "--methods", "adm-fusion,kiss-icp", "-j", "2"), "[4/4]"),
        (_cli("benchmark", "export", "--store", store, "-o", tmp_path / "export", "-s", "05",
              "--conditions", "lidar-dropout"), "[2/2]"),
    ]
    for cmd, shows in steps:
        code, text = run(cmd)
        assert code == 0, f"{how}: {cmd[3:5]} exited {code}:\n{text[-3000:]}"
        assert not any(bad in text for bad in BAD), f"{how}: {cmd[3:5]}:\n{text[-3000:]}"
        assert shows in text, f"{how}: {cmd[3:5]} shows no {shows!r}:\n{text[-3000:]}"
