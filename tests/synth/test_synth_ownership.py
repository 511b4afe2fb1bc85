"""`synth ... --overwrite` replaces only an earlier output of the same generator, never a user folder, a folder
holding an input, or a link; the marker it leaves is ignored by the readers."""

from __future__ import annotations

import json

import pytest

from admbench.cli.main import main
from admbench.ownership import MARKER, output_kind
from admbench.synth import generate_carla_loc, generate_kitti
from admbench.synth.carla_loc import CarlaSensors
from tests.cli_output import one_error_line as _one_error_line
from tests.cli_output import snapshot as _snapshot

KITTI = ["--frames", "2", "--image-size", "64x20", "--lidar-beams", "8", "--lidar-columns", "64", "--workers", "1",
         "--no-progress"]
CARLA = ["--frames", "2", "--camera-size", "32x24", "--lidar-channels", "8", "--lidar-points-per-second", "10240",
         "--weather", "ClearNoon", "--dynamics", "static", "--workers", "1", "--no-progress"]


@pytest.mark.parametrize("command, options", [("kitti", KITTI), ("carla-loc", CARLA)])
def test_overwrite_refuses_a_user_folder_and_keeps_it(tmp_path, capsys, command, options):
    user = tmp_path / "thesis"
    user.mkdir()
    (user / "thesis.tex").write_text("\\documentclass{article}\n")
    before = _snapshot(user)
    assert main(["synth", command, "-o", str(user), *options, "--overwrite"]) == 2
    line = _one_error_line(capsys, user)
    assert "refusing to delete a folder admbench did not write" in line
    assert _snapshot(user) == before
    assert not (tmp_path / "thesis.partial").exists()
    assert main(["synth", command, "-o", str(user), *options]) == 2  # without --overwrite: no suggestion to use it
    assert "--overwrite" not in _one_error_line(capsys, user)
    assert _snapshot(user) == before


@pytest.mark.parametrize("command, options, kind", [("kitti", KITTI, "synth-kitti"),
                                                    ("carla-loc", CARLA, "synth-carla-loc")])
def test_output_is_marked_and_overwrite_replaces_an_earlier_output(tmp_path, capsys, command, options, kind):
    out = tmp_path / "out"
    assert main(["synth", command, "-o", str(out), *options]) == 0
    assert output_kind(out) == kind
    assert json.loads((out / MARKER).read_text())["admbench_output"] == kind
    first = _snapshot(out)
    assert main(["synth", command, "-o", str(out), *options]) == 2
    assert "--overwrite" in _one_error_line(capsys, out)  # its own output: the way to replace it is named
    assert main(["synth", command, "-o", str(out), *options, "--overwrite"]) == 0
    assert _snapshot(out) == first  # the same request gives the same bytes, marker included


def test_overwrite_refuses_a_folder_holding_the_trajectory_it_reads(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["synth", "kitti", "-o", str(out), *KITTI]) == 0
    trajectory = out / "my_poses.txt"
    trajectory.write_bytes((out / "odometry" / "dataset" / "poses" / "00.txt").read_bytes())
    before = _snapshot(out)
    assert main(["synth", "kitti", "-o", str(out), *KITTI, "--trajectory", str(trajectory), "--overwrite"]) == 2
    assert "contains the input" in _one_error_line(capsys, out)
    assert _snapshot(out) == before


def test_overwrite_refuses_the_other_generators_output(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["synth", "carla-loc", "-o", str(out), *CARLA]) == 0
    before = _snapshot(out)
    assert main(["synth", "kitti", "-o", str(out), *KITTI, "--overwrite"]) == 2
    assert "is an admbench synth-carla-loc, not a synth-kitti" in _one_error_line(capsys, out)
    assert _snapshot(out) == before


@pytest.mark.parametrize("dangling", [False, True])
def test_a_symbolic_link_as_output_is_refused(tmp_path, capsys, dangling):
    target = tmp_path / "real"
    if not dangling:
        assert main(["synth", "kitti", "-o", str(target), *KITTI]) == 0
    before = _snapshot(target) if target.exists() else None
    link = tmp_path / "link"
    link.symlink_to(target)
    for extra in ([], ["--overwrite"]):
        assert main(["synth", "kitti", "-o", str(link), *KITTI, *extra]) == 2
        assert "symbolic link" in _one_error_line(capsys, link)
    assert link.is_symlink() and (_snapshot(target) if target.exists() else None) == before
    assert not (tmp_path / "link.partial").exists()


def test_a_foreign_partial_folder_beside_the_output_is_not_deleted(tmp_path, capsys):
    stage = tmp_path / "out.partial"
    stage.mkdir()
    (stage / "draft.txt").write_text("mine\n")
    assert main(["synth", "kitti", "-o", str(tmp_path / "out"), *KITTI]) == 2
    assert "out.partial" in _one_error_line(capsys, tmp_path / "out")
    assert (stage / "draft.txt").read_text() == "mine\n"


def test_library_overwrite_true_into_fresh_and_earlier_folders(tmp_path):
    """What the demo does: overwrite=True into its own folders, new or written by an earlier run."""
    sensors = CarlaSensors(camera_width=32, camera_height=24, lidar_channels=8, lidar_points_per_second=10240)
    for _ in range(2):
        generate_kitti(tmp_path / "k", frames=2, image_size=(64, 20), lidar_beams=8, lidar_columns=64, workers=1,
                       overwrite=True)
        generate_carla_loc(tmp_path / "c", frames=2, weathers=("ClearNoon",), dynamics=("static",), sensors=sensors,
                           workers=1, overwrite=True)
    assert output_kind(tmp_path / "k") == "synth-kitti" and output_kind(tmp_path / "c") == "synth-carla-loc"


def test_readers_ignore_the_marker_at_the_raw_root(tmp_path):
    from admbench.preprocess.readers.carla_loc import open_carla_loc
    from admbench.preprocess.readers.kitti import open_kitti

    k, c = tmp_path / "k", tmp_path / "c"
    assert main(["synth", "kitti", "-o", str(k), *KITTI]) == 0
    assert main(["synth", "carla-loc", "-o", str(c), *CARLA]) == 0
    assert (k / MARKER).is_file() and (c / MARKER).is_file()
    spec = open_kitti(k / "odometry" / "dataset", raw_root=k / "raw")
    assert [s.name for s in spec.sources] == ["00"]
    spec = open_carla_loc(c, sensors=("lidar", "rgb", "imu"))
    assert [s.name for s in spec.sources] == ["Town01/ClearNoon/static"]
    assert main(["preprocess", "carla-loc", str(c), "-o", str(tmp_path / "c.zarr"), "--sensors", "lidar,imu",
                 "--no-progress", "-j", "1"]) == 0


@pytest.mark.slow
def test_ctrl_c_with_frame_workers_is_one_line_and_resumable(tmp_path):
    """SIGINT to the whole process group (what Ctrl-C does): the workers stay quiet, the parent reports once."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    out = tmp_path / "k"
    cmd = [sys.executable, "-m", "admbench.cli.main", "synth", "kitti", "-o", str(out), "--frames", "2000",
           "--image-size", "64x20", "--lidar-beams", "8", "--lidar-columns", "128", "--workers", "2", "--no-progress"]
    from tests.terminal import sigint_state, start_job

    proc = start_job(cmd, cwd=Path(__file__).resolve().parents[2], stderr=subprocess.PIPE, text=True)
    markers = tmp_path / "k.partial" / ".resume" / "frames" / "00"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if markers.is_dir() and len(list(markers.iterdir())) >= 3:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    os.killpg(proc.pid, signal.SIGINT)
    err = proc.communicate(timeout=120)[1]
    assert proc.returncode == 130, f"{err}\n{sigint_state()}"
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1 and "resume" in err, err
    assert not out.exists() and markers.is_dir()
