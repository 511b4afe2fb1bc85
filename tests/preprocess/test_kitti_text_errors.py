"""Broken poses/NN.txt, times.txt and OXTS packet files: one line naming the file and line, exit 2, no store."""

from __future__ import annotations

from pathlib import Path

import pytest

from admbench.cli.main import main
from tests.preprocess.kitti_tree import odometry_tree, raw_tree


def _preprocess(root: Path, out: Path, *extra: str) -> int:
    return main(["preprocess", "kitti", str(root), "-o", str(out), "--no-progress", "--sensors", "lidar",
                 "--lidar-height", "8", "--lidar-width", "32", *extra])


def _edit_line(path: Path, index: int, edit) -> None:
    lines = path.read_text().splitlines()
    lines[index] = edit(lines[index])
    path.write_text("\n".join(lines) + "\n")


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


@pytest.fixture
def tree(real_fixtures, tmp_path):
    return odometry_tree(real_fixtures, tmp_path)


@pytest.mark.parametrize("edit, problem", [
    (lambda line: " ".join(["nan", *line.split()[1:]]), "line 3: NaN or infinite value"),
    (lambda line: " ".join(line.split()[:11]), "line 3: 11 numbers, expected 12"),
    (lambda line: " ".join(["x1.0", *line.split()[1:]]), "line 3: not a number: 'x1.0'"),
    (lambda line: " ".join(["2.0", *line.split()[1:]]), "line 3: rotation is not orthonormal"),
])
def test_bad_pose_line_named_and_no_store(tree, tmp_path, capsys, edit, problem):
    _edit_line(tree / "poses/00.txt", 2, edit)
    assert _preprocess(tree, tmp_path / "s.zarr") == 2
    err = _one_error_line(capsys)
    assert "poses/00.txt, " + problem in err
    assert not (tmp_path / "s.zarr").exists()


@pytest.mark.parametrize("text, problem", [
    ("inf", "line 2: NaN or infinite value"), ("0.1 0.2", "line 2: 2 numbers, expected 1"),
    ("zero", "line 2: not a number: 'zero'"), ("", "line 2: 0 numbers, expected 1"),
])
def test_bad_times_line_named(tree, tmp_path, capsys, text, problem):
    _edit_line(tree / "sequences/00/times.txt", 1, lambda _: text)
    assert _preprocess(tree, tmp_path / "s.zarr") == 2
    assert "times.txt, " + problem in _one_error_line(capsys)


@pytest.mark.parametrize("edit, problem", [
    (lambda line: " ".join(line.split()[:29]), "line 1: 29 fields, expected 30"),
    (lambda line: line + " 7", "line 1: 31 fields, expected 30"),
    (lambda line: " ".join([*line.split()[:17], "fast", *line.split()[18:]]),
     "line 1: field 18 is not a number: 'fast'"),
    (lambda line: " ".join([*line.split()[:18], "nan", *line.split()[19:]]), "line 1: field 19 is NaN or infinite"),
    (lambda line: " ".join([*line.split()[:17], "3e38", *line.split()[18:]]),
     "line 1: field 18 (3e38) is not a plausible"),
])
def test_bad_oxts_packet_named(real_fixtures, tmp_path, capsys, edit, problem):
    root = odometry_tree(real_fixtures, tmp_path)
    raw = raw_tree(real_fixtures, tmp_path, root)
    packet = sorted((raw / "2011_10_03/2011_10_03_drive_0027_extract/oxts/data").glob("*.txt"))[7]
    _edit_line(packet, 0, edit)
    assert _preprocess(root, tmp_path / "s.zarr", "--raw", str(raw), "--sensors", "lidar,imu") == 2
    err = _one_error_line(capsys)
    assert f"oxts/data/{packet.name}, {problem}" in err
    assert not (tmp_path / "s.zarr").exists()


def test_clean_tree_still_builds(real_fixtures, tmp_path, capsys):
    root = odometry_tree(real_fixtures, tmp_path)
    raw = raw_tree(real_fixtures, tmp_path, root)
    assert _preprocess(root, tmp_path / "s.zarr", "--raw", str(raw), "--sensors", "lidar,imu") == 0


def test_pose_jump_and_far_position_named(tree, tmp_path, capsys):
    _edit_line(tree / "poses/00.txt", 4, lambda line: " ".join([*line.split()[:3], "25.0", *line.split()[4:]]))
    assert _preprocess(tree, tmp_path / "a.zarr") == 2
    assert "poses/00.txt, line 5: pose moves" in _one_error_line(capsys)
    _edit_line(tree / "poses/00.txt", 4, lambda line: " ".join([*line.split()[:3], "1e308", *line.split()[4:]]))
    assert _preprocess(tree, tmp_path / "b.zarr") == 2
    assert "poses/00.txt, line 5: position 1e+308 m is beyond 1e+07 m" in _one_error_line(capsys)


@pytest.mark.parametrize("key, edit, problem", [
    ("P2", lambda v: ["nan", *v[1:]], "P2 holds NaN, infinite or implausibly large"),
    ("P2", lambda v: ["0"] * 12, "P2's left 3x3 block is singular"),
    ("Tr", lambda v: ["2.0", *v[1:]], "Tr's rotation is not orthonormal"),
])
def test_bad_calibration_values(tree, tmp_path, capsys, key, edit, problem):
    calib = tree / "sequences/00/calib.txt"
    lines = [f"{key}: {' '.join(edit(line.split()[1:]))}" if line.startswith(f"{key}:") else line
             for line in calib.read_text().splitlines()]
    calib.write_text("\n".join(lines) + "\n")
    assert _preprocess(tree, tmp_path / "s.zarr") == 2
    assert f"calib.txt: {problem}" in _one_error_line(capsys)


@pytest.mark.parametrize("text, problem", [
    (b"Nr. Sequence name Start End\n00: 2011_10_03_drive_0027 000000\n", ", line 2: expected 'NN: DATE_drive_XXXX"),
    (b"00: 2011_10_Infinity_drive_0027 000000 000005\n", ", line 1: bad mapping entry"),
    (b"00: 2011_10_03_drive_0027 000000 00000\xe9\n", ": not ASCII text (byte 38)"),
])
def test_bad_mapping_named(real_fixtures, tmp_path, capsys, text, problem):
    root = odometry_tree(real_fixtures, tmp_path)
    raw = raw_tree(real_fixtures, tmp_path, root)
    (root.parent / "mapping.txt").write_bytes(text)
    assert _preprocess(root, tmp_path / "s.zarr", "--raw", str(raw), "--sensors", "lidar,imu") == 2
    assert f"mapping.txt{problem}" in _one_error_line(capsys)


def test_sequence_missing_from_mapping_names_the_mapping(real_fixtures, tmp_path, capsys):
    root = odometry_tree(real_fixtures, tmp_path)
    raw = raw_tree(real_fixtures, tmp_path, root)
    (root.parent / "mapping.txt").write_text("01: 2011_10_03_drive_0027 000000 000005\n")
    assert _preprocess(root, tmp_path / "s.zarr", "--raw", str(raw), "--sensors", "lidar,imu") == 2
    assert f"no entry in the odometry->raw mapping ({root.parent / 'mapping.txt'})" in _one_error_line(capsys)
