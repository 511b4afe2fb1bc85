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
