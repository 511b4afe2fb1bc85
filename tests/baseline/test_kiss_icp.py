"""`admbench baseline kiss-icp`: KISS-ICP through admbench's readers, scored by admbench's evaluator."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from admbench.cli.main import main
from admbench.eval import evaluate, load_ground_truth, load_predictions


def _score(out, gt_folder, seq):
    return evaluate(load_predictions(out / "trajectories", [seq]), load_ground_truth(gt_folder)).sequences[seq]


def test_real_six_scans_agree_with_ground_truth(real_fixtures, tmp_path, capsys):
    root = real_fixtures / "kitti_odom_seq00_velodyne"
    out = tmp_path / "kiss"
    assert main(["baseline", "kiss-icp", str(root), "-o", str(out), "--no-progress"]) == 0
    assert "frames/s" in capsys.readouterr().out
    s = _score(out, root / "poses", "00")
    # Stated agreement on the real fixture: consecutive-frame RPE below 0.2 m and 0.25 deg (RMSE). The GT moves
    # 0.86 m per frame; these six scans register at ~0.70 m per frame, as an independent alignment of the same
    # scans also finds (tests/data/README.md), so the residual lies between scans and poses, not in the wrapper.
    assert s.n_poses == 6
    assert s.rpe["translation"]["rmse"] < 0.2 and s.rpe["rotation"]["rmse"] < 0.25
    pred = np.loadtxt(out / "trajectories" / "00.txt").reshape(-1, 3, 4)
    step = np.diff(pred[:, :, 3], axis=0)
    assert np.all(step[:, 2] > 0.6) and np.all(np.abs(step[:, :2]) < 0.1)  # forward is cam0 +z, as in poses/00.txt
    assert np.allclose(pred[0], np.loadtxt(root / "poses" / "00.txt", max_rows=1).reshape(3, 4))
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["kiss_icp_version"] and cfg["kiss_icp"]["mapping"]["voxel_size"] == 1.0
    assert cfg["kitti_scan_correction"] is True and cfg["sequences"]["00"]["frames"] == 6
    assert cfg["sequences"]["00"]["extrinsic_source"].startswith("calib.txt Tr")
    assert not (out / "config.yaml.partial").exists()


def test_unknown_sequence_and_bad_option_are_one_line_errors(real_fixtures, tmp_path, capsys):
    root = real_fixtures / "kitti_odom_seq00_velodyne"
    assert main(["baseline", "kiss-icp", str(root), "-o", str(tmp_path / "a"), "--sequences", "07"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "sequence 07 not found" in err
    assert main(["baseline", "kiss-icp", str(root), "-o", str(tmp_path / "b"), "--dataset", "nuscenes"]) == 2
    assert "--dataset must be one of kitti, carla-loc, rosbag" in capsys.readouterr().err
    assert not (tmp_path / "a" / "config.yaml").exists()


@pytest.mark.slow
def test_synthetic_kitti_layout_drift_below_two_percent(tmp_path):
    from admbench.synth import generate_kitti
    from admbench.synth.trajectory import MotionLimits

    raw = tmp_path / "raw"
    generate_kitti(raw, sequences=("05",), frames=250, seed=0, image_size=(32, 16), lidar_beams=32,
                   lidar_columns=512, motion=MotionLimits(stop_probability=0.0))
    root = raw / "odometry" / "dataset"
    out = tmp_path / "kiss"
    assert main(["baseline", "kiss-icp", str(root), "-o", str(out), "--sequences", "05", "--no-progress"]) == 0
    s = _score(out, root / "poses", "05")
    assert s.drift.count > 0
    assert s.drift.t_rel_percent < 2.0, s.drift
    assert np.allclose(np.loadtxt(out / "ground_truth" / "05.txt"), np.loadtxt(root / "poses" / "05.txt"))


def _scene_bag(path, n=5, step=0.5):
    """A bag of n sweeps of a static box room seen from a sensor moving +x during each sweep; every point has
    its capture time (field t, s into the sweep) and is seen from where the sensor was at that time."""
    from admbench.synth.rosbag_writer import _BagOut

    rng = np.random.default_rng(0)
    walls = np.concatenate([np.c_[rng.uniform(-20, 20, 3000), np.full(3000, s * 8.0), rng.uniform(-1, 3, 3000)]
                            for s in (-1, 1)] + [np.c_[np.full(1500, s * 20.0), rng.uniform(-8, 8, 1500),
                                                       rng.uniform(-1, 3, 1500)] for s in (-1, 1)] +
                           [np.c_[rng.uniform(-20, 20, 4000), rng.uniform(-8, 8, 4000), np.full(4000, -1.0)]] +
                           [np.c_[rng.uniform(-1, 1, 300) + x, rng.uniform(-1, 1, 300) + y, rng.uniform(-1, 2, 300)]
                            for x, y in ((5, 3), (-6, -4), (12, -2))])
    bag = _BagOut(path, "rosbag1")
    field = bag.T["sensor_msgs/msg/PointField"]
    for k in range(n):
        ns = 10**9 + k * 10**8
        pts = np.zeros(len(walls), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("intensity", "<f4"), ("t", "<f4")])
        t = np.sort(rng.uniform(0.0, 0.1, len(walls))).astype(np.float32)
        local = walls - np.c_[(k + t / 0.1) * step, np.zeros(len(t)), np.zeros(len(t))]  # skewed: moving sweep
        pts["x"], pts["y"], pts["z"] = local.T
        pts["t"] = t
        msg = bag.T["sensor_msgs/msg/PointCloud2"](
            header=bag.header(ns, "lidar"), height=1, width=len(pts),
            fields=[field(name=nm, offset=4 * i, datatype=7, count=1) for i, nm in
                    enumerate(("x", "y", "z", "intensity", "t"))],
            is_bigendian=False, point_step=20, row_step=20 * len(pts), data=pts.view(np.uint8).reshape(-1),
            is_dense=True)
        bag.write("/points", "sensor_msgs/msg/PointCloud2", ns, msg)
        pose = np.eye(4)
        pose[0, 3] = k * step
        bag.write("/gt", "geometry_msgs/msg/PoseStamped", ns, bag.pose(ns, pose))
    bag.close()
    return path


def test_bag_with_per_point_times_is_deskewed(tmp_path):
    bag = _scene_bag(tmp_path / "room.bag", n=6)
    from admbench.preprocess.readers.rosbag import open_rosbag

    frame = open_rosbag([bag], lidar_topic="/points", gt_topic="/gt").sources[0].frame(1)
    assert frame.point_times is not None and 0.0 <= frame.point_times.min() < frame.point_times.max() <= 0.1
    steps = {}
    for deskew in ("--deskew", "--no-deskew"):
        out = tmp_path / deskew
        assert main(["baseline", "kiss-icp", str(bag), "--dataset", "rosbag", "--lidar-topic", "/points",
                     "--gt-topic", "/gt", "-o", str(out), "--no-progress", deskew]) == 0
        cfg = yaml.safe_load((out / "config.yaml").read_text())
        assert cfg["sequences"]["room"]["deskew"] == ("per-point times from the reader" if deskew == "--deskew"
                                                     else "off")
        steps[deskew] = np.diff(np.loadtxt(out / "trajectories" / "room.txt").reshape(-1, 3, 4)[:, 0, 3])
    # The times reach KISS-ICP's deskewing (the estimates differ) and both runs track the 0.5 m steps. At constant
    # velocity every sweep is skewed alike, so registration without deskewing is already accurate here; deskewing
    # starts from KISS-ICP's zero-motion prior and overshoots once (~0.18 m) before it settles.
    assert not np.allclose(steps["--deskew"], steps["--no-deskew"], rtol=0, atol=1e-6)
    for v in steps.values():
        assert np.abs(v - 0.5).mean() < 0.1 and np.abs(v[-2:] - 0.5).max() < 0.06, steps
