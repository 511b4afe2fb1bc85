"""Operating-system failures about a path the user gave are one line `error: PATH: STRERROR`, exit 2; Ctrl-C is
exit 130 with one line saying how to resume."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from admbench.cli.main import INTERRUPTED, main
from tests.read_only import make_read_only, make_writable

LIDAR = ["--lidar-height", "8", "--lidar-width", "64", "--sensors", "lidar"]


@pytest.fixture(scope="module")
def synth(tmp_path_factory):
    root = tmp_path_factory.mktemp("oserr") / "synth"
    assert main(["synth", "kitti", "-o", str(root), "--frames", "3", "--seed", "5", "--image-size", "64x20",
                 "--lidar-beams", "8", "--lidar-columns", "64", "--workers", "1", "--no-progress"]) == 0
    return root


def _args(synth, out, *extra):
    return ["preprocess", "kitti", str(synth / "odometry" / "dataset"), "--raw", str(synth / "raw"), "-o", str(out),
            "--no-progress", "-j", "1", *LIDAR, *extra]


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert "Traceback" not in err and len(lines) == 1, err
    return lines[0]


def test_a_file_name_longer_than_the_filesystem_allows(synth, tmp_path, capsys):
    out = tmp_path / ("x" * 256)
    assert main(_args(synth, out)) == 2
    line = _one_line(capsys.readouterr().err)
    assert line.startswith(f"error: {out}") and line.endswith(os.strerror(36)), line  # ENAMETOOLONG
    assert list(tmp_path.iterdir()) == []


def test_a_read_only_output_folder(synth, tmp_path, monkeypatch, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    out = ro / "s.zarr"
    if not make_read_only(ro):  # the same failure as the OS would raise, where it cannot be made for real
        real_mkdir = os.mkdir

        def mkdir(path, *args, **kwargs):
            if Path(path).parent == ro:
                raise PermissionError(13, os.strerror(13), str(path))
            return real_mkdir(path, *args, **kwargs)

        monkeypatch.setattr(os, "mkdir", mkdir)
    try:
        assert main(_args(synth, out)) == 2
        line = _one_line(capsys.readouterr().err)
        assert line in (f"error: {out}: {os.strerror(13)}", f"error: {out}: {os.strerror(1)}"), line  # EACCES/EPERM
        assert list(ro.iterdir()) == []
    finally:
        make_writable(ro)


def test_ctrl_c_is_exit_130_with_one_line(synth, tmp_path, monkeypatch, capsys):
    import admbench.preprocess.pipeline as pipeline

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "run_preprocess", interrupted)
    assert main(_args(synth, tmp_path / "s.zarr")) == 130
    assert _one_line(capsys.readouterr().err) == INTERRUPTED == "interrupted; rerun the same command to resume"


def test_synth_reports_its_own_interruption_once(tmp_path, monkeypatch, capsys):
    import admbench.synth.kitti as synth_kitti

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(synth_kitti, "generate_kitti", interrupted)
    assert main(["synth", "kitti", "-o", str(tmp_path / "k"), "--frames", "3", "--no-progress"]) == 130
    line = _one_line(capsys.readouterr().err)
    assert line.startswith("interrupted") and "resume" in line


@pytest.mark.parametrize("breaking", ["\n", "\r", "\u2028", "\x85"])
def test_a_path_holding_a_line_break_is_still_one_error_line(tmp_path, capsys, breaking):
    missing = tmp_path / f"pred{breaking}x"
    assert main(["eval", str(missing), "--gt", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and err.startswith("error: ")
    assert str(missing).replace(breaking, repr(breaking)[1:-1]) in err
