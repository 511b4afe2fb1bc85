"""`admbench preprocess rosbag`: a bag written by `synth --format` rebuilds the native layout's store; bad bags
are one-line errors naming the bag (and frame)."""

from __future__ import annotations

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.store import check_store, open_store
from admbench.synth.rosbag_writer import _BagOut

ARRAYS = ("lidar", "rgb", "imu", "imu_valid", "time")


@pytest.fixture(scope="module")
def native(tmp_path_factory):
    """A tiny synthetic KITTI layout written natively and as bags (rosbag1 via the CLI), and its native store."""
    tmp = tmp_path_factory.mktemp("bag")
    raw = tmp / "raw"
    assert main(["synth", "kitti", "-o", str(raw), "-s", "05", "--frames", "6", "--seed", "1", "--image-size", "64x20",
                 "--lidar-beams", "16", "--lidar-columns", "256", "--workers", "1", "--no-progress",
                 "--format", "rosbag1"]) == 0
    store = tmp / "native.zarr"
    assert main(["preprocess", "kitti", str(raw / "odometry" / "dataset"), "--raw", str(raw / "raw"), "-o", str(store),
                 "--no-progress", "-j", "1", "--lidar-height", "16", "--lidar-width", "256"]) == 0
    return tmp, raw, store


def _bag_store(tmp, bag, name, extra=()):
    out = tmp / f"{name}.zarr"
    assert main(["preprocess", "rosbag", str(bag), "-o", str(out), "--imu-topic", "/imu", "--camera-topic", "/image_2",
                 "--extrinsics", str(bag.parent / "extrinsics.yaml"), "--no-progress", "-j", "1",
                 "--lidar-height", "16", "--lidar-width", "256", *extra]) == 0
    return out


@pytest.mark.parametrize("fmt", ["rosbag1", "rosbag2", "rosbag2-mcap"])
def test_bag_and_native_layout_give_identical_stores(native, fmt):
    tmp, raw, native_store = native
    if fmt == "rosbag1":
        bag = raw / "bags" / "05.bag"
    else:
        from admbench.synth.rosbag_writer import write_kitti_bags

        bag = write_kitti_bags(raw / "odometry" / "dataset", raw / "raw", tmp / fmt, fmt)[0]
        # a finished bag carries its final name inside too (rosbag2 names its data file after its folder)
        assert bag.name == "05" and not any("partial" in p.name for p in (tmp / fmt).rglob("*")), \
            sorted(p.name for p in (tmp / fmt).rglob("*"))
        assert any(p.stem == "05" for p in bag.iterdir() if p.suffix in (".db3", ".mcap"))
    out = _bag_store(tmp, bag, fmt, ["--gt-topic", "/gt"])
    assert check_store(out) == []
    a, b = open_store(native_store), open_store(out)
    assert a.sequences() == b.sequences() == ["05"]
    for name in ARRAYS:
        assert np.array_equal(a.read("05", name), b.read("05", name)), name
    # Ground truth through a PoseStamped topic passes a quaternion, which makes the rotation exactly orthonormal:
    # poses/NN.txt holds 10 significant digits, so the two differ by up to ~5e-9, not bit for bit.
    assert np.allclose(a.read("05", "pose"), b.read("05", "pose"), rtol=0, atol=1e-8)
    assert np.array_equal(np.asarray(a["05"].attrs["T_cam0_velo"]), np.asarray(b["05"].attrs["T_body_lidar"]))


def test_bag_staging_deletes_only_its_own_leftover(native):
    from admbench.ownership import OwnershipError, write_marker
    from admbench.synth.rosbag_writer import STAGE_KIND, write_kitti_bags

    tmp, raw, _ = native
    out = tmp / "staged"
    mine = out / ".05.partial"                    # a user's folder with the staging name
    mine.mkdir(parents=True)
    (mine / "thesis.tex").write_text("keep me")
    with pytest.raises(OwnershipError):
        write_kitti_bags(raw / "odometry" / "dataset", raw / "raw", out, "rosbag2")
    assert (mine / "thesis.tex").read_text() == "keep me"
    (mine / "thesis.tex").unlink()
    write_marker(mine, STAGE_KIND)                # an interrupted run's own leftover is cleared
    (mine / "05").mkdir()
    bag = write_kitti_bags(raw / "odometry" / "dataset", raw / "raw", out, "rosbag2")[0]
    assert bag == out / "05" and not mine.exists()


def test_ground_truth_from_a_kitti_file_is_bit_identical(native):
    tmp, raw, native_store = native
    gt = raw / "odometry" / "dataset" / "poses" / "05.txt"
    out = _bag_store(tmp, raw / "bags" / "05.bag", "gtfile", ["--gt", str(gt)])
    assert np.array_equal(open_store(native_store).read("05", "pose"), open_store(out).read("05", "pose"))


def _write_bag(path, stamps_ns, gt_stamps_ns=None, lidar_type="pointcloud"):
    bag = _BagOut(path, "rosbag1")
    pts = np.random.default_rng(0).normal(size=(50, 4)).astype(np.float32) * 5
    for i, ns in enumerate(stamps_ns):  # recorded in order; the header stamps are the sensor's
        log = STAMPS[0] + i * 10**8
        if lidar_type == "pointcloud":
            bag.write("/velodyne", "sensor_msgs/msg/PointCloud2", log, bag.pointcloud(ns, pts))
        else:
            bag.write("/velodyne", "geometry_msgs/msg/PoseStamped", log, bag.pose(ns, np.eye(4)))
    for ns in (stamps_ns if gt_stamps_ns is None else gt_stamps_ns):
        bag.write("/gt", "geometry_msgs/msg/PoseStamped", ns, bag.pose(ns, np.eye(4)))
    bag.close()
    return path


STAMPS = [10**9 + k * 10**8 for k in range(4)]


@pytest.mark.parametrize("case, stamps, gt_stamps, lidar_type, args, message", [
    ("topic missing", STAMPS, None, "pointcloud", ["--lidar-topic", "/points"],
     "topic /points not in the bag; topics present: /velodyne (sensor_msgs/msg/PointCloud2), /gt"),
    ("wrong type", STAMPS, None, "pose", [],
     "topic /velodyne has message type geometry_msgs/msg/PoseStamped, expected sensor_msgs/msg/PointCloud2"),
    ("stamps not increasing", [STAMPS[0], STAMPS[2], STAMPS[1], STAMPS[3]], None, "pointcloud", [],
     "frame 2: /velodyne header stamps not increasing"),
    ("no gt for a frame", STAMPS, STAMPS[:2] + STAMPS[3:], "pointcloud", [],
     "frame 2: no ground-truth pose within 0.050 s of the sweep"),
])
def test_bad_bags_are_one_line_errors(tmp_path, capsys, case, stamps, gt_stamps, lidar_type, args, message):
    bag = _write_bag(tmp_path / "bad.bag", stamps, gt_stamps, lidar_type)
    out = tmp_path / "s.zarr"
    assert main(["preprocess", "rosbag", str(bag), "-o", str(out), "--gt-topic", "/gt", "--no-progress",
                 *args]) == 2, case
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "bad.bag" in err and message in err, err
    assert not (out / "zarr.json").exists()
