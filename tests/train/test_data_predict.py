"""Windows, normalisation and validity; whole-sequence stitching of predictions."""

import numpy as np
import pytest
import torch

from admbench.errors import AdmbenchError
from admbench.geometry.se3 import relative_motions
from admbench.predict.stitch import predict_sequence, window_starts
from admbench.windows.dataset import Augment, WindowDataset
from tests.train.fake_store import make_fake_store


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("s") / "fake.zarr")


def test_windows_targets_and_validity(store):
    data = WindowDataset([store], ["lidar", "imu"], window=10, stride=3)
    assert len(data) == 3 * len(range(0, 36 - 10, 3))
    item = data[0]
    assert item["inputs"]["lidar"].shape == (11, 6, 8, 32)
    assert item["inputs"]["imu"].shape == (10, 16, 6)
    assert item["target"].shape == (10, 4, 4)
    # step 1 of the first window ends at frame 1: its IMU window is valid; frame 0's is not stored as a step
    assert bool(item["valid"]["imu"].all())
    view = data.store(0)["a"]
    np.testing.assert_allclose(item["target"].numpy(), relative_motions(view.read("pose", 0, 11)), atol=1e-6)


def test_unknown_or_missing_sensor_is_a_clear_error(store):
    with pytest.raises(AdmbenchError, match="no 'rgb' array"):
        WindowDataset([store], ["rgb", "imu"])
    with pytest.raises(AdmbenchError, match="unknown sensor"):
        WindowDataset([store], ["sonar"])
    with pytest.raises(AdmbenchError, match="not found"):
        WindowDataset([store], ["imu"], sequences=["zz"])


def test_store_of_another_format_is_refused(tmp_path):
    path = make_fake_store(tmp_path / "old.zarr", {"a": "train"}, fmt_version=99)
    with pytest.raises(AdmbenchError, match="99"):
        WindowDataset([path], ["imu"])


def test_augmentation_is_seeded_and_dropout_masks(store):
    aug = Augment(sensor_dropout=1.0)
    data = WindowDataset([store], ["lidar", "imu"], augment=aug, seed=3)
    item = data[5]
    assert not item["valid"]["lidar"].any() or not item["valid"]["imu"].any()
    noisy = WindowDataset([store], ["imu"], augment=Augment(imu_noise=0.5), seed=3)
    a, b = noisy[2]["inputs"]["imu"], noisy[2]["inputs"]["imu"]
    assert torch.equal(a, b)
    noisy.set_epoch(1)
    assert not torch.equal(a, noisy[2]["inputs"]["imu"])


@pytest.mark.parametrize("n,window", [(25, 10), (21, 10), (11, 10), (5, 10), (2, 10)])
def test_window_plan_covers_every_step_once(n, window):
    covered = []
    for start, steps, first_new in window_starts(n, window):
        covered += list(range(start + first_new, start + steps))
    assert covered == list(range(n - 1))


class _Oracle(torch.nn.Module):
    """Returns the ground-truth motion of each window, to test stitching without training."""

    sensors = ["imu"]

    def __init__(self, data):
        super().__init__()
        self.data = data

    def forward(self, batch):
        from admbench.geometry import torch_se3

        self.calls = getattr(self, "calls", 0) + 1
        target = batch["target_for_test"]
        return {"translation": target[..., :3, 3], "euler": torch_se3.matrix_to_euler(target[..., :3, :3]),
                "weights": {b: torch.ones(target.shape[:2] + (1,)) for b in ("translation", "rotation")}}


def test_stitched_prediction_of_perfect_steps_reproduces_ground_truth(store, monkeypatch):
    data = WindowDataset([store], ["imu"], window=10)
    original = data.load

    def load_with_target(*args, **kwargs):
        item = original(*args, **kwargs)
        item["inputs"]["target_for_test"] = item["target"].double()
        return item

    monkeypatch.setattr(data, "load", load_with_target)
    pred = predict_sequence(_Oracle(data), data, 0, "c", window=10)
    np.testing.assert_allclose(pred.poses, pred.gt, atol=1e-5)
    assert np.isnan(pred.weights["translation"][0]).all()
    assert np.allclose(pred.weights["rotation"][1:], 1.0)


def test_eval_takes_ground_truth_from_a_store(store, tmp_path):
    from admbench.cli.main import main
    from admbench.eval.trajectory_io import load_ground_truth, prediction_file, write_kitti

    gt = load_ground_truth(store)
    assert set(gt) == {"a", "b", "c"} and gt["a"].poses.shape == (36, 4, 4) and gt["a"].timestamps is not None
    write_kitti(prediction_file(tmp_path / "pred", "c"), gt["c"].poses)
    assert main(["eval", str(tmp_path / "pred"), "--gt", str(store), "--json", str(tmp_path / "r.json")]) == 0
    import json

    res = json.loads((tmp_path / "r.json").read_text())["sequences"]["c"]
    assert res["ate_raw"]["rmse"] < 1e-9


def test_prediction_normalises_with_the_training_statistics(tmp_path):
    """A held-out store built separately has its own statistics; a model's inputs must be normalised with
    the ones it was trained with (recorded in its checkpoints), else every input is shifted."""
    train = make_fake_store(tmp_path / "train.zarr", frames=24)
    held_out = make_fake_store(tmp_path / "held_out.zarr", frames=24, seed=5,
                               statistics={"imu": {"mean": [0.5] * 6, "std": [2.0] * 6}})
    recorded = WindowDataset([train], ["imu"], window=4).statistics()
    assert recorded["dataset"] == "fake" and recorded["channels"]["imu"][0] == [0.0] * 6
    own = WindowDataset([held_out], ["imu"], window=4).load(0, "a", 0, 4)["inputs"]["imu"]
    trained = WindowDataset([held_out], ["imu"], window=4, statistics=recorded).load(0, "a", 0, 4)["inputs"]["imu"]
    raw = WindowDataset([held_out], ["imu"], window=4, statistics={"dataset": "fake", "channels": {
        "imu": [[0.0] * 6, [1.0] * 6]}}).load(0, "a", 0, 4)["inputs"]["imu"]
    assert torch.allclose(trained, raw) and not torch.allclose(own, trained)
    assert torch.allclose(own[1:], (trained[1:] - 0.5) / 2.0, atol=1e-6)
