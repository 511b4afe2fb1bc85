"""Bad KITTI inputs: a clear error naming file and frame, or (when asked) an invalid frame — never a
complete store with bad data."""

from __future__ import annotations

import os

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.store import StoreError, check_store, open_store
from tests.preprocess.kitti_tree import odometry_tree


def _run(root, out, *extra):
    return main(["preprocess", "kitti", str(root), "-o", str(out), "--no-progress", "--sensors", "lidar",
                 "--shard-frames", "2", *extra])


def _replace(path, data: bytes):
    os.unlink(path)
    path.write_bytes(data)


@pytest.fixture
def tree(real_fixtures, tmp_path):
    return odometry_tree(real_fixtures, tmp_path)


def test_bin_size_not_multiple_of_16(tree, tmp_path, capsys):
    scan = tree / "sequences/00/velodyne/000003.bin"
    _replace(scan, b"\0" * 1000)
    assert _run(tree, tmp_path / "s.zarr") == 2
    err = capsys.readouterr().err
    assert "000003.bin, frame 3: size 1000 bytes is not a multiple of 16" in err
    with pytest.raises(StoreError, match="incomplete"):
        open_store(tmp_path / "s.zarr")
    assert any("incomplete" in p for p in check_store(tmp_path / "s.zarr"))


def test_empty_scan_marked_invalid_when_asked(tree, tmp_path, capsys):
    _replace(tree / "sequences/00/velodyne/000002.bin", b"")
    assert _run(tree, tmp_path / "a.zarr") == 2
    assert "000002.bin, frame 2: empty velodyne scan" in capsys.readouterr().err
    assert _run(tree, tmp_path / "b.zarr", "--skip-bad-frames") == 0
    assert "lidar frame 2: " in capsys.readouterr().out
    store = open_store(tmp_path / "b.zarr")
    assert store.read("00", "frame_valid").all()  # time and pose were readable: the frame keeps them
    assert store.read("00", "lidar_valid").tolist() == [True, True, False, True, True, True]
    assert np.isfinite(store.read("00", "pose")).all() and np.isfinite(store.read("00", "time")).all()
    assert "empty velodyne scan" in store["00"].attrs["invalid_sensor_frames"]["lidar"]["2"]
    assert check_store(tmp_path / "b.zarr") == []


def test_missing_image(real_fixtures, tmp_path, capsys):
    root = odometry_tree(real_fixtures, tmp_path, images=True)
    (root / "sequences/00/image_2/000004.png").unlink()
    assert main(["preprocess", "kitti", str(root), "-o", str(tmp_path / "s.zarr"), "--no-progress",
                 "--sensors", "lidar,rgb"]) == 2
    assert "image_2/000004.png, frame 4: missing image" in capsys.readouterr().err


def test_calib_without_tr(tree, tmp_path, capsys):
    calib = tree / "sequences/00/calib.txt"
    calib.write_text("\n".join(line for line in calib.read_text().splitlines() if not line.startswith("Tr")) + "\n")
    assert _run(tree, tmp_path / "s.zarr") == 2
    err = capsys.readouterr().err
    assert "calib.txt: no Tr in calib.txt" in err
    assert not (tmp_path / "s.zarr").exists()


def test_calib_with_a_byte_order_mark_says_so(tree, tmp_path, capsys):
    calib = tree / "sequences/00/calib.txt"
    _replace(calib, b"\xef\xbb\xbf" + calib.read_bytes())
    assert _run(tree, tmp_path / "s.zarr") == 2
    err = capsys.readouterr().err
    assert "calib.txt: starts with a byte-order mark" in err and "no P0" not in err, err
    assert not (tmp_path / "s.zarr").exists()


def test_poses_and_times_of_different_lengths(tree, tmp_path, capsys):
    poses = tree / "poses/00.txt"
    poses.write_text("".join(poses.read_text().splitlines(keepends=True)[:5]))
    assert _run(tree, tmp_path / "s.zarr") == 2
    assert "poses/00.txt: 5 poses but times.txt has 6 lines" in capsys.readouterr().err


def test_non_monotonic_times(tree, tmp_path, capsys):
    times = tree / "sequences/00/times.txt"
    values = np.loadtxt(times)
    values[3] = values[1]
    times.write_text("\n".join(f"{v:e}" for v in values) + "\n")
    assert _run(tree, tmp_path / "s.zarr") == 2
    assert "times.txt, line 4:" in capsys.readouterr().err


def test_non_monotonic_raw_timestamps(tmp_path):
    from admbench.errors import InputError
    from admbench.preprocess.transforms.imu import parse_timestamps

    path = tmp_path / "timestamps.txt"
    path.write_text("2011-10-03 12:00:00.100000001\n2011-10-03 12:00:00.200000000\n2011-10-03 12:00:00.150000000\n")
    with pytest.raises(InputError, match=r"timestamps.txt, line 3: .*non-monotonic"):
        parse_timestamps(path)
    path.write_text("2011-10-03 12:00:00.100000001\n2011-10-03 12:00:00.100000002\n")
    assert np.diff(parse_timestamps(path)).tolist() == [1]  # nanosecond precision kept


def test_sequence_03_without_raw_data(real_fixtures, tmp_path, capsys):
    root = odometry_tree(real_fixtures, tmp_path)
    (root / "sequences/00").rename(root / "sequences/03")
    (root / "poses/00.txt").rename(root / "poses/03.txt")
    (tmp_path / "raw").mkdir()   # a raw root without the drive of 03 (the stores are written beside it, not in it)
    args = ["preprocess", "kitti", str(root), "-s", "03", "--raw", str(tmp_path / "raw"), "--no-progress"]
    assert main([*args, "-o", str(tmp_path / "a.zarr")]) == 2
    err = capsys.readouterr().err
    assert "sequence 03 has no raw data" in err and "--allow-missing-imu" in err
    assert main([*args, "-o", str(tmp_path / "b.zarr"), "--sensors", "lidar"]) == 0
    assert main([*args, "-o", str(tmp_path / "c.zarr"), "--sensors", "lidar,imu", "--allow-missing-imu"]) == 0
    store = open_store(tmp_path / "c.zarr")
    assert not store.read("03", "imu_valid").any()
    assert any("all IMU windows invalid" in w for w in store.attrs["summary"]["warnings"])
    assert check_store(tmp_path / "c.zarr") == []
