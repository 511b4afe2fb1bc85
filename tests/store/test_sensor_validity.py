"""A frame whose only problem is one sensor keeps its time and pose; that sensor's frame is invalid."""

from __future__ import annotations

import numpy as np

from admbench.eval.trajectory_io import load_ground_truth
from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
from admbench.store import check_store, open_store
from admbench.windows.dataset import WindowDataset
from tests.store.helpers import SMALL, toy_spec

SENSORS = ("lidar", "imu", "rgb")


def test_bad_scan_invalidates_only_lidar(tmp_path):
    out = tmp_path / "s.zarr"
    summary = run_preprocess(SMALL, PreprocessRequest(toy_spec(12, sensors=SENSORS, bad_lidar={6}), out, progress=False,
                                                      on_error="mark"))
    store = open_store(out)
    seq = store["a"]
    assert seq.read("frame_valid").all()
    assert seq.read("lidar_valid").tolist() == [True] * 6 + [False] + [True] * 5
    assert seq.read("rgb_valid").all() and seq.read("rgb", 6, 7).any()  # the image of that frame was kept
    assert np.isclose(seq.read("time")[6], 0.6) and seq.read("pose")[6][0, 3] == 6.0
    assert not seq.read("lidar", 6, 7).any()
    assert "truncated scan" in seq.attrs["invalid_sensor_frames"]["lidar"]["6"]
    assert "1 invalid lidar frame(s) (time and pose kept)" in summary.format()
    assert check_store(out) == []
    # training: windows over frame 6 are kept, with the LiDAR steps touching it masked and zeroed
    data = WindowDataset([out], ["lidar", "imu"], window=4, sequences=["a"])
    starts = [w.start for w in data.windows]
    assert starts == list(range(0, 12 - 4))
    item = data.load(0, "a", 4, 4)  # frames 4..8: steps 5->6 and 6->7 use frame 6
    assert item["valid"]["lidar"].tolist() == [True, False, False, True]
    assert item["valid"]["imu"].all()
    assert not item["inputs"]["lidar"][2].any()
    # eval --gt STORE: the pose of frame 6 is ground truth as any other
    gt = load_ground_truth(out)["a"]
    assert np.isfinite(gt.poses).all() and len(gt.poses) == 12


def test_unreadable_frame_is_still_invalid_as_a_whole(tmp_path):
    out = tmp_path / "s.zarr"
    run_preprocess(SMALL, PreprocessRequest(toy_spec(8, sensors=SENSORS, bad={3}), out, progress=False,
                                            on_error="mark"))
    seq = open_store(out)["a"]
    assert seq.read("frame_valid").tolist() == [True] * 3 + [False] + [True] * 4
    assert not seq.read("lidar_valid")[3] and not seq.read("imu_valid")[3]


def test_scan_empty_after_range_filter_is_invalid_with_a_warning(tmp_path):
    out = tmp_path / "s.zarr"
    summary = run_preprocess(SMALL, PreprocessRequest(toy_spec(8, sensors=("lidar", "imu"), near={2, 5}), out,
                                                      progress=False))
    seq = open_store(out)["a"]
    assert seq.read("frame_valid").all()
    assert seq.read("lidar_valid").tolist() == [True, True, False, True, True, False, True, True]
    assert seq.attrs["counters"]["lidar.empty_scans"] == 2
    text = summary.format()
    assert "warning: a: 2 LiDAR scan(s) with no point in the range filter, stored as invalid LiDAR frames " \
           "(frames 2, 5)" in text
    assert open_store(out).attrs["summary"]["empty_lidar_scans"] == 3  # and frame 2 of the 3-frame "b/c"
    assert "no LiDAR point within [0.5, 120.0] m" in seq.attrs["invalid_sensor_frames"]["lidar"]["2"]
    assert check_store(out) == []
