"""KITTI's scan correction is for the HDL-64E's real scans: a synthetic tree in KITTI's layout is recorded as such
and KISS-ICP leaves the correction out there, as it keeps it for real scans."""

import yaml

from admbench.cli.main import main
from admbench.preprocess.readers.kitti import open_kitti, recorded_by
from admbench.synth import generate_kitti


def test_synthetic_trees_are_recorded_and_get_no_scan_correction(tmp_path, real_fixtures):
    raw = tmp_path / "synth"
    generate_kitti(raw, sequences=("00",), frames=12, seed=1, image_size=(64, 20), lidar_beams=8, lidar_columns=128,
                   workers=1)
    assert recorded_by(raw / "odometry" / "dataset") == "synthetic"
    assert open_kitti(raw / "odometry" / "dataset", sensors=("lidar",)).attrs["recorded"] == "synthetic"
    assert recorded_by(real_fixtures / "kitti_odom_seq00_velodyne") == "sensor"
    out = tmp_path / "kiss"
    assert main(["baseline", "kiss-icp", str(raw / "odometry" / "dataset"), "-o", str(out), "--no-progress"]) == 0
    assert yaml.safe_load((out / "config.yaml").read_text())["kitti_scan_correction"] is False
    forced = tmp_path / "forced"
    assert main(["baseline", "kiss-icp", str(raw / "odometry" / "dataset"), "-o", str(forced), "--no-progress",
                 "--kitti-correction"]) == 0
    assert yaml.safe_load((forced / "config.yaml").read_text())["kitti_scan_correction"] is True
    (raw / "synth.yaml").write_text("generator: someone else\n")
    assert recorded_by(raw / "odometry" / "dataset") == "sensor"
