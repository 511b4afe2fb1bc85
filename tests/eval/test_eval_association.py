"""Pairing predictions with ground truth: by stamp when both sides have stamps, else frame by frame."""

import numpy as np
import pytest

from admbench.errors import InputError
from admbench.eval import Trajectory, evaluate
from admbench.eval.association import match
from admbench.geometry.se3 import euler_to_matrix, make_pose


def _curve(n: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n)
    rot = euler_to_matrix(np.stack([0 * s, 0 * s, 2.0 * s], axis=1))
    return make_pose(rot, np.stack([30 * np.sin(2 * s), 0 * s, 30 * (1 - np.cos(2 * s))], axis=1))


def test_same_stamps_pair_exactly_like_frame_by_frame():
    poses, t = _curve(50), np.arange(50) * 0.1
    noisy = poses.copy()
    noisy[:, :3, 3] += np.random.default_rng(0).normal(0, 0.05, (50, 3))
    by_stamp = evaluate({"a": Trajectory(noisy, t)}, {"a": Trajectory(poses, t)}).sequences["a"]
    by_index = evaluate({"a": noisy}, {"a": poses}).sequences["a"]
    assert by_stamp.matched_by == "timestamps" and by_index.matched_by == "index"
    assert by_stamp.ate_aligned == by_index.ate_aligned and by_stamp.rpe == by_index.rpe


def test_a_late_start_and_missing_frames_pair_each_prediction_with_its_own_frame():
    poses, t = _curve(60), np.arange(60) * 0.1
    keep = np.r_[np.arange(10, 30), np.arange(35, 60)]
    m = match(Trajectory(poses[keep], t[keep] + 0.003), Trajectory(poses, t))
    assert m.method == "timestamps" and (m.unmatched_pred, m.unmatched_gt) == (0, 60 - len(keep))
    np.testing.assert_array_equal(m.gt.poses, poses[keep])


def test_unpairable_inputs_are_errors_naming_the_prediction(tmp_path):
    poses = _curve(20)
    file = tmp_path / "05.txt"
    with pytest.raises(InputError, match=r"05.txt.*only 0 of 20 poses have a ground-truth pose within 0.01 s"):
        match(Trajectory(poses, np.arange(20) * 0.1 + 100.0, file), Trajectory(poses, np.arange(20) * 0.1))
    with pytest.raises(InputError, match=r"prediction has 19 poses but ground truth .* has 20"):
        match(Trajectory(poses[:19], None, file), Trajectory(poses, np.arange(20) * 0.1))
