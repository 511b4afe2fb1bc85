"""`preprocess --overwrite` deletes only an admbench store that holds no input; anything else is one line, exit 2,
and every byte of it stays where it was."""

from __future__ import annotations

import json

import pytest

from admbench.cli.main import main
from admbench.store import StoreWriter, check_store, open_store
from tests.cli_output import one_error_line as _one_error_line
from tests.cli_output import snapshot as _snapshot

LIDAR = ["--lidar-height", "8", "--lidar-width", "64", "--sensors", "lidar,rgb", "--rgb-height", "8",
         "--rgb-width", "16"]


@pytest.fixture(scope="module")
def synth(tmp_path_factory):
    """A tiny synthetic KITTI tree: OUT/odometry/dataset and OUT/raw."""
    root = tmp_path_factory.mktemp("own") / "synth"
    assert main(["synth", "kitti", "-o", str(root), "--frames", "3", "--seed", "4", "--image-size", "64x20",
                 "--lidar-beams", "8", "--lidar-columns", "64", "--workers", "1", "--no-progress"]) == 0
    return root


def _preprocess(synth, out, *extra):
    return main(["preprocess", "kitti", str(synth / "odometry" / "dataset"), "--raw", str(synth / "raw"),
                 "-o", str(out), "--no-progress", "-j", "1", *LIDAR, *extra])


def test_overwrite_refuses_a_user_folder_and_keeps_it(synth, tmp_path, capsys):
    user = tmp_path / "thesis"
    user.mkdir()
    (user / "thesis.tex").write_text("\\documentclass{article}\n")
    (user / "figures").mkdir()
    (user / "figures" / "a.pdf").write_bytes(b"%PDF-1.4")
    before = _snapshot(user)
    assert _preprocess(synth, user, "--overwrite") == 2
    line = _one_error_line(capsys, user)
    assert "not an admbench store" in line and "refusing to delete" in line
    assert _snapshot(user) == before


def test_without_overwrite_a_user_folder_is_refused_without_suggesting_overwrite(synth, tmp_path, capsys):
    user = tmp_path / "notes"
    user.mkdir()
    (user / "thesis.tex").write_text("keep me\n")
    assert _preprocess(synth, user) == 2
    line = _one_error_line(capsys, user)
    assert "--overwrite" not in line and "not an admbench store" in line
    assert _snapshot(user) == {"thesis.tex": b"keep me\n"}


@pytest.mark.parametrize("which", ["odometry root", "raw root", "folder holding both"])
def test_overwrite_refuses_an_input(synth, capsys, which):
    out = {"odometry root": synth / "odometry" / "dataset", "raw root": synth / "raw",
           "folder holding both": synth}[which]
    before = _snapshot(synth)
    assert _preprocess(synth, out, "--overwrite") == 2
    line = _one_error_line(capsys, out)
    assert ("is the input" if which != "folder holding both" else "contains the input") in line
    assert _snapshot(synth) == before


def test_overwrite_replaces_a_complete_and_an_interrupted_store(synth, tmp_path, capsys):
    out = tmp_path / "s.zarr"
    assert _preprocess(synth, out) == 0
    capsys.readouterr()
    assert _preprocess(synth, out) == 0  # complete and the same command: nothing to do, and it says so
    assert "already complete, made with the same data and parameters; nothing to do" in capsys.readouterr().out
    assert _preprocess(synth, out, "--overwrite") == 0
    assert check_store(out) == []
    other = tmp_path / "interrupted.zarr"
    StoreWriter(other, dataset="toy", params={"other": 1}, shard_frames=2).close()  # admbench_format, complete False
    assert json.loads((other / "zarr.json").read_text())["attributes"]["complete"] is False
    assert _preprocess(synth, other, "--overwrite") == 0
    assert open_store(other).attrs["complete"] is True


def test_an_empty_folder_is_a_new_store(synth, tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    assert _preprocess(synth, out) == 0
    assert check_store(out) == []


def test_overwrite_through_a_symbolic_link_is_refused(synth, tmp_path, capsys):
    store = tmp_path / "s.zarr"
    assert _preprocess(synth, store) == 0
    before = _snapshot(store)
    link = tmp_path / "link.zarr"
    link.symlink_to(store)
    assert _preprocess(synth, link, "--overwrite") == 2
    assert "symbolic link" in _one_error_line(capsys, link)
    assert link.is_symlink() and _snapshot(store) == before


def test_a_dangling_symbolic_link_as_output_is_one_line(synth, tmp_path, capsys):
    link = tmp_path / "gone.zarr"
    link.symlink_to(tmp_path / "nowhere")
    for extra in ([], ["--overwrite"]):
        assert _preprocess(synth, link, *extra) == 2
        assert "symbolic link" in _one_error_line(capsys, link)
        assert link.is_symlink() and not (tmp_path / "nowhere").exists()


def test_synth_overwrite_refuses_a_store_and_preprocess_refuses_a_synth_tree(synth, tmp_path, capsys):
    store = tmp_path / "s.zarr"
    assert _preprocess(synth, store) == 0
    before = _snapshot(store)
    assert main(["synth", "kitti", "-o", str(store), "--frames", "3", "--overwrite", "--no-progress"]) == 2
    assert "is an admbench store, not a synth-kitti" in _one_error_line(capsys, store)
    assert _snapshot(store) == before
