"""Degradations (fed but bad, seeded per window, recorded) and the common body frame of training targets."""

import numpy as np
import pytest

from admbench.degrade.window import Degradation, for_prediction, parse_all
from admbench.errors import ConfigError
from admbench.geometry.se3 import relative_motions
from admbench.predict.stitch import predict_sequence
from admbench.windows.dataset import Augment, WindowDataset
from admbench.windows.motion_frame import POSE_FRAME_ROTATION, from_body, to_body
from tests.train.fake_store import curving_poses, make_fake_store
from tests.train.test_data_predict import _Oracle


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("d") / "fake.zarr", frames=40)


def test_specs_parse_with_defaults_and_bad_ones_say_why():
    assert Degradation.parse("rgb=noise:60") == Degradation("rgb", "noise", 60.0)
    assert Degradation.parse("lidar=range") == Degradation("lidar", "range", 10.0)
    assert str(Degradation.parse("rgb=black")) == "rgb=black"
    for bad, why in (("rgb", "SENSOR=KIND"), ("sonar=noise", "unknown sensor"), ("rgb=blur", "unknown kind"),
                     ("rgb=black:3", "takes no level"), ("imu=noise:x", "not a number"), ("imu=noise:-1", ">= 0")):
        with pytest.raises(ConfigError, match=why):
            Degradation.parse(bad)
    with pytest.raises(ConfigError, match="more than once"):
        parse_all(["imu=noise", "imu=bias"])
    with pytest.raises(ConfigError, match="unknown kind"):
        Augment.from_config({"degrade": ["lidar=fog"], "degrade_prob": 0.5})


def test_training_degradation_is_seeded_per_window_recorded_and_not_a_mask(store):
    aug = Augment.from_config({"degrade": ["lidar=dropout:0.9", "imu=bias:5"], "degrade_prob": 0.5})
    data = WindowDataset([store], ["lidar", "imu"], window=5, augment=aug, seed=3)
    clean = WindowDataset([store], ["lidar", "imu"], window=5)
    again = WindowDataset([store], ["lidar", "imu"], window=5, augment=aug, seed=3)
    kinds = []
    for i in range(len(data)):
        item, ref = data[i], clean[i]
        assert item["degraded"] == again[i]["degraded"]                       # seeded
        kinds.append(item["degraded"])
        for sensor in ("lidar", "imu"):
            assert (item["valid"][sensor] == ref["valid"][sensor]).all()      # still fed: validity unchanged
            same = np.array_equal(item["inputs"][sensor].numpy(), ref["inputs"][sensor].numpy())
            assert same == (not item["degraded"].startswith(sensor)), (i, sensor, item["degraded"])
    assert {"", "lidar=dropout:0.9", "imu=bias:5"} == set(kinds)
    assert 0.25 < np.mean([k != "" for k in kinds]) < 0.75
    data.set_epoch(1)
    assert [data[i]["degraded"] for i in range(len(data))] != kinds             # a new draw each epoch


def test_test_time_degradation_on_alternating_spans_only(store):
    data = WindowDataset([store], ["lidar", "imu"], window=5, sequences=["c"])
    clean = WindowDataset([store], ["lidar", "imu"], window=5, sequences=["c"])
    data.test_degradations, record = for_prediction(data, ["lidar=range:0.5"], span=8)
    assert record == {"degradations": ["lidar=range:0.5"], "frames": {"c": [[8, 16], [24, 32]]}}
    for start in (0, 5, 10, 20, 30):
        a = data.load(0, "c", start, 5)["inputs"]["lidar"].numpy()
        b = clean.load(0, "c", start, 5)["inputs"]["lidar"].numpy()
        bad = np.array([8 <= f < 16 or 24 <= f < 32 for f in range(start, start + 6)])
        changed = np.array([not np.array_equal(a[k], b[k]) for k in range(6)])
        assert (changed == bad).all(), start
    with pytest.raises(ConfigError, match="no rgb sensor"):
        for_prediction(data, ["rgb=black"])


def test_targets_are_body_frame_for_kitti_and_predictions_return_to_cam0(tmp_path):
    body, _, _ = curving_poses(40, 1)                  # x forward, y left, z up
    C = POSE_FRAME_ROTATION["kitti"]
    T = np.eye(4)
    T[:3, :3] = C
    cam0 = body @ np.linalg.inv(T)                      # the same drive as KITTI cam0 poses: z forward
    assert relative_motions(cam0)[:, 2, 3].mean() > 0.3 and abs(relative_motions(cam0)[:, 0, 3]).mean() < 0.05
    np.testing.assert_allclose(to_body(relative_motions(cam0), C), relative_motions(body), atol=1e-12)
    np.testing.assert_allclose(from_body(relative_motions(body), C), relative_motions(cam0), atol=1e-12)
    path = make_fake_store(tmp_path / "k.zarr", {"c": "test"}, frames=40, dataset="kitti")
    kitti = WindowDataset([path], ["imu"], window=10)
    native = WindowDataset([path], ["imu"], window=10, motion_frame="native")
    t_body, t_native = kitti[0]["target"].double().numpy(), native[0]["target"].double().numpy()
    np.testing.assert_allclose(t_body, to_body(t_native, C), atol=1e-5)
    # a model predicting the body-frame targets perfectly reproduces the cam0 ground truth
    original = kitti.load

    def load_with_target(*args, **kwargs):
        item = original(*args, **kwargs)
        item["inputs"]["target_for_test"] = item["target"].double()
        return item

    kitti.load = load_with_target
    pred = predict_sequence(_Oracle(kitti), kitti, 0, "c", window=10)
    np.testing.assert_allclose(pred.poses, pred.gt, atol=1e-4)
