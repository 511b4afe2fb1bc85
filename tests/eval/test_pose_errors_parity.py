"""The numpy ATE / RPE (`pose_errors`, what `evaluate` uses) give evo's own numbers (`evo_metrics`, evo's API):
per pose, per pair and every statistic, on the real KITTI 00 pair and on random trajectories."""

from __future__ import annotations

import numpy as np
import pytest
from evo.core.filters import FilterException

from admbench.errors import InputError
from admbench.eval import evaluate, evo_metrics, pose_errors, read_kitti
from admbench.geometry.se3 import euler_to_matrix, make_pose

# Equal to the bit on this venv; the tolerance only allows for another BLAS rounding a 4x4 product otherwise.
REL = 1e-12


def _kitti00(real_fixtures):
    folder = real_fixtures / "evo_kitti00"
    return read_kitti(folder / "KITTI_00_gt.txt").poses, read_kitti(folder / "KITTI_00_ORB.txt").poses


def _random(seed: int, n: int = 400):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.normal(size=(n, 3)), axis=0)
    gt = make_pose(euler_to_matrix(rng.normal(size=(n, 3))), t)
    pred = make_pose(euler_to_matrix(rng.normal(size=(n, 3)) * 2), 1.3 * t + rng.normal(size=(n, 3)))
    return gt, pred


def _same_stats(mine: dict, evos: dict) -> None:
    assert mine.keys() == evos.keys()
    for key, value in evos.items():
        assert mine[key] == (pytest.approx(value, rel=REL, abs=1e-14) if isinstance(value, float) else value), key


@pytest.mark.parametrize("case", ["kitti00", "random"])
def test_ate_equals_evo(real_fixtures, case):
    gt, pred = _kitti00(real_fixtures) if case == "kitti00" else _random(1)
    for align in pose_errors.ALIGNMENTS:
        ape, _, _ = evo_metrics.ape_metric(gt, pred, align)
        np.testing.assert_allclose(pose_errors.ate_errors(gt, pred, align), ape.error, rtol=REL, atol=1e-14)
        _same_stats(pose_errors.ate(gt, pred, align), evo_metrics.ate(gt, pred, align))


@pytest.mark.parametrize("case", ["kitti00", "random"])
@pytest.mark.parametrize("delta,unit", [(1, "frames"), (10, "frames"), (5.0, "m"), (100.0, "m")])
def test_rpe_equals_evo(real_fixtures, case, delta, unit):
    gt, pred = _kitti00(real_fixtures) if case == "kitti00" else _random(2)
    errors = pose_errors.rpe_errors(gt, pred, delta, unit)
    for key, metric in evo_metrics.rpe_metrics(gt, pred, delta, unit).items():
        np.testing.assert_allclose(errors[key], metric.error, rtol=REL, atol=1e-14, err_msg=key)
    mine, evos = pose_errors.rpe(gt, pred, delta, unit), evo_metrics.rpe(gt, pred, delta, unit)
    for key in ("translation", "rotation"):
        _same_stats(mine[key], evos[key])


def test_collinear_path_has_no_alignment_as_in_evo():
    n = 50
    gt = make_pose(np.broadcast_to(np.eye(3), (n, 3, 3)), np.outer(np.arange(n, dtype=float), [1.0, 0.0, 0.0]))
    mine, evos = pose_errors.ate(gt, gt.copy(), "se3"), evo_metrics.ate(gt, gt.copy(), "se3")
    assert mine["count"] == evos["count"] == 0 and mine["note"] == evos["note"]


def test_what_evo_refuses_is_refused_the_same_way():
    gt, pred = _random(3, 30)
    with pytest.raises(FilterException):                # no pair 100 frames apart: evo's own exception
        pose_errors.rpe(gt, pred, 100, "frames")
    bad = pred.copy()
    bad[5, :3, :3] *= 1 + 2e-5                            # outside evo's SO(3) tolerance
    with pytest.raises(pose_errors.RotationRefused, match="not a valid SO"):
        pose_errors.rpe(gt, bad, 1, "frames")
    with pytest.raises(InputError, match="evo refuses a rotation"):
        evaluate({"00": bad}, {"00": gt})


def test_median_is_numpys():
    rng = np.random.default_rng(4)
    for n in (1, 2, 3, 4, 7, 8, 1000, 1001):
        values = rng.normal(size=n) * 10
        assert pose_errors.median(values) == float(np.median(values))
    assert np.isnan(pose_errors.median(np.array([1.0, np.nan, 2.0])))
