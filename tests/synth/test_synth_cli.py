"""The `admbench synth` commands: documented options, output, and one-line errors."""

from __future__ import annotations

import subprocess
import sys

import pykitti

from admbench.cli.main import main


def test_help_documents_options_and_defaults():
    out = subprocess.run([sys.executable, "-m", "admbench.cli.main", "synth", "kitti", "--help"],
                         capture_output=True, text=True, check=True, env={"COLUMNS": "200", "PATH": ""}).stdout
    for opt in ("--frames", "--seed", "--image-size", "--lidar-beams", "--lidar-columns", "--trajectory", "1241x376",
                "2083"):
        assert opt in out


def test_cli_writes_a_readable_tree_and_errors_exit_2(tmp_path, capsys):
    out = tmp_path / "k"
    assert main(["synth", "kitti", "-o", str(out), "--frames", "4", "--image-size", "64x20",
                 "--lidar-beams", "8", "--lidar-columns", "64", "--seed", "3"]) == 0
    assert len(pykitti.odometry(out / "odometry" / "dataset", "00")) == 4
    assert main(["synth", "kitti", "-o", str(out), "--frames", "4"]) == 2
    assert "not empty" in capsys.readouterr().err
    assert main(["synth", "kitti", "-o", str(tmp_path / "x"), "--image-size", "big"]) == 2


def test_carla_loc_cli(tmp_path):
    out = tmp_path / "c"
    assert main(["synth", "carla-loc", "-o", str(out), "--frames", "3", "--camera-size", "32x24",
                 "--lidar-channels", "8", "--lidar-points-per-second", "20480", "--weather", "FoggyNoon",
                 "--dynamics", "static", "--town", "Town02"]) == 0
    assert (out / "Town02" / "common_data.pkl").is_file()
    assert len(list((out / "Town02" / "FoggyNoon" / "static" / "stereo_l").iterdir())) == 3
    assert main(["synth", "carla-loc", "-o", str(tmp_path / "bad"), "--weather", "Sunny"]) == 2
