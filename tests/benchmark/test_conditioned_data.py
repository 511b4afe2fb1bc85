"""The learned model's windows under a condition: clean is the plain dataset, a condition changes only its
sensor's input, an outage masks the sensor's steps (as an invalid frame is masked), and the wrapped dataset is
left as it was."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from admbench.benchmark.conditioned_data import ConditionedDataset
from admbench.windows.dataset import WindowDataset
from tests.train.fake_store import make_fake_store


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    store = make_fake_store(tmp_path_factory.mktemp("cd") / "fake.zarr", frames=24)
    return WindowDataset([store], ["lidar", "imu"], window=4, sequences=["c"])


def _load(d, start=8):
    return d.load(0, "c", start, 4)


def test_clean_is_the_plain_dataset(data):
    plain, clean = _load(data), _load(ConditionedDataset.wrap(data, "clean", "-", 0))
    for s in ("lidar", "imu"):
        torch.testing.assert_close(plain["inputs"][s], clean["inputs"][s], rtol=0, atol=0)
        assert torch.equal(plain["valid"][s], clean["valid"][s])


def test_a_condition_changes_only_its_sensor(data):
    plain = _load(data)
    noisy = _load(ConditionedDataset.wrap(data, "imu-noise", "heavy", 0))
    assert not torch.equal(plain["inputs"]["imu"], noisy["inputs"]["imu"])
    assert torch.equal(plain["inputs"]["lidar"], noisy["inputs"]["lidar"])
    again = _load(ConditionedDataset.wrap(data, "imu-noise", "heavy", 0))
    assert torch.equal(noisy["inputs"]["imu"], again["inputs"]["imu"])
    assert torch.equal(_load(data)["inputs"]["imu"], plain["inputs"]["imu"])      # the wrapped one is untouched


def test_an_outage_masks_the_steps_that_touch_it(data):
    d = ConditionedDataset.wrap(data, "lidar-outage", "heavy", 0)
    gone = d.masks(0, "c")["lidar"]
    start = int(np.flatnonzero(gone)[0]) - 2                 # a window that enters the outage
    item = d.load(0, "c", start, 4)
    frames = gone[start:start + 5]
    assert frames.any() and not frames.all()
    want_valid = ~(frames[:-1] | frames[1:])
    assert item["valid"]["lidar"].tolist() == want_valid.tolist()
    assert not item["inputs"]["lidar"][torch.from_numpy(frames)].any()
    assert item["inputs"]["lidar"][torch.from_numpy(~frames)].any()
    assert torch.equal(item["inputs"]["imu"], data.load(0, "c", start, 4)["inputs"]["imu"])
    assert item["valid"]["imu"].tolist() == data.load(0, "c", start, 4)["valid"]["imu"].tolist()


def test_missing_camera_frames_are_drawn_per_frame_and_leave_a_model_without_a_camera_alone(data):
    from admbench.degrade import conditions
    from tests.benchmark.helpers import context

    masks = {sev: conditions.masked_frames("camera-missing", sev, "rgb", context()) for sev in conditions.SEVERITIES}
    assert masks["heavy"].all()                                               # heavy: no image at all
    assert 0 < masks["light"].sum() < masks["moderate"].sum() < masks["heavy"].sum()
    assert not (masks["light"] & ~masks["moderate"]).any()                   # the same draw per frame, thresholded
    assert conditions.masked_frames("camera-missing", "moderate", "lidar", context()) is None
    d = ConditionedDataset.wrap(data, "camera-missing", "heavy", 0)       # a LiDAR-IMU model: nothing masked
    assert d.masks(0, "c") == {}
    item, plain = _load(d), _load(data)
    for s in ("lidar", "imu"):
        assert torch.equal(item["inputs"][s], plain["inputs"][s]) and torch.equal(item["valid"][s], plain["valid"][s])
