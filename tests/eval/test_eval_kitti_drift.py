"""KITTI drift: the official devkit's numbers on real data, and the definition on hand-checked paths."""

import math

import numpy as np
import pytest

from admbench.eval import evaluate, kitti_drift, pool, read_kitti
from admbench.geometry.se3 import make_pose

LENGTHS = range(100, 900, 100)

# Official devkit output for ORB-SLAM2 vs KITTI 00 (fixtures/evo_kitti00/devkit_reference.md).
DEVKIT_T_REL, DEVKIT_R_REL, DEVKIT_SEGMENTS = 0.699734, 0.253352, 3283
DEVKIT_BY_LENGTH = {100: (445, 1.009080, 0.614279), 200: (431, 0.874378, 0.352647), 300: (424, 0.780862, 0.252834),
                    400: (416, 0.718873, 0.207223), 500: (408, 0.655320, 0.171179), 600: (399, 0.571993, 0.148582),
                    700: (385, 0.492590, 0.120451), 800: (375, 0.415861, 0.100014)}


def test_matches_official_devkit_on_kitti00(real_fixtures):
    folder = real_fixtures / "evo_kitti00"
    d = kitti_drift(read_kitti(folder / "KITTI_00_gt.txt").poses, read_kitti(folder / "KITTI_00_ORB.txt").poses)
    assert d.count == DEVKIT_SEGMENTS
    assert d.t_rel_percent == pytest.approx(DEVKIT_T_REL, rel=1e-4)
    assert d.r_rel_deg_per_100m == pytest.approx(DEVKIT_R_REL, rel=1e-4)
    bins = {int(b["length_m"]): b for b in d.by_length()}
    assert sorted(bins) == list(LENGTHS)
    for length, (n, t_rel, r_rel) in DEVKIT_BY_LENGTH.items():
        assert bins[length]["segments"] == n
        assert bins[length]["t_rel_percent"] == pytest.approx(t_rel, rel=1e-4)
        assert bins[length]["r_rel_deg_per_100m"] == pytest.approx(r_rel, rel=1e-4)


def _straight(n: int) -> np.ndarray:
    """n poses 1 m apart along the camera's z axis (forward), no rotation."""
    return make_pose(np.broadcast_to(np.eye(3), (n, 3, 3)), np.stack([np.zeros(n), np.zeros(n), np.arange(n)], 1))


def _hand_segments(n: int):
    """Segments of a 1 m/frame straight path: from f = 0, 10, ...; the end is the first frame more than L
    beyond f (strict >), i.e. f + L + 1, and it must exist."""
    return [(f, L) for f in range(0, n, 10) for L in LENGTHS if f + L + 1 <= n - 1]


def test_scale_error_gives_that_error_per_length():
    n, s = 1001, 0.02
    gt = _straight(n)
    pred = gt.copy()
    pred[:, :3, 3] *= 1 + s
    d = kitti_drift(gt, pred)
    segs = _hand_segments(n)
    assert d.count == len(segs) == sum((999 - L) // 10 + 1 for L in LENGTHS)
    # error over a segment of L+1 metres is s (L+1), divided by the nominal L, as the devkit does
    expected = 100 * np.mean([s * (L + 1) / L for _, L in segs])
    assert d.t_rel_percent == pytest.approx(expected, rel=1e-9)
    assert d.r_rel_deg_per_100m == pytest.approx(0.0, abs=1e-9)
    assert 2.0 < d.t_rel_percent < 2.03                            # ~ the 2 % scale error


def test_constant_yaw_rate_bias_gives_known_r_rel():
    n, bias = 1001, math.radians(0.01)                            # 0.01 deg per frame, i.e. per metre
    gt = _straight(n)
    c, s_ = math.cos(bias), math.sin(bias)
    step = make_pose(np.array([[c, 0, s_], [0, 1, 0], [-s_, 0, c]]), np.array([0.0, 0.0, 1.0]))
    pred = [np.eye(4)]
    for _ in range(n - 1):
        pred.append(pred[-1] @ step)
    d = kitti_drift(gt, np.array(pred))
    # the rotation error over frames f..f+L+1 is (L+1) * bias, per nominal metre L
    expected = 100 * math.degrees(np.mean([bias * (L + 1) / L for _, L in _hand_segments(n)]))
    assert d.r_rel_deg_per_100m == pytest.approx(expected, rel=1e-6)
    assert 1.0 < d.r_rel_deg_per_100m < 1.02                       # ~ 1 deg per 100 m


def test_pooling_is_over_segments_not_a_mean_of_means():
    gt_a, gt_b = _straight(1001), _straight(301)
    pa, pb = gt_a.copy(), gt_b.copy()
    pa[:, :3, 3] *= 1.01
    pb[:, :3, 3] *= 1.05
    da, db = kitti_drift(gt_a, pa), kitti_drift(gt_b, pb)
    pooled = pool([da, db])
    assert pooled.count == da.count + db.count
    expected = (da.t_rel_percent * da.count + db.t_rel_percent * db.count) / (da.count + db.count)
    assert pooled.t_rel_percent == pytest.approx(expected)
    assert pooled.t_rel_percent != pytest.approx((da.t_rel_percent + db.t_rel_percent) / 2)


def test_short_sequence_has_no_segment_not_a_crash():
    gt = _straight(80)                                             # 79 m < 100 m
    pred = gt.copy()
    pred[:, :3, 3] *= 1.1
    result = evaluate({"short": pred}, {"short": gt})
    d = result.sequences["short"].drift
    assert d.count == 0 and math.isnan(d.t_rel_percent) and math.isnan(d.r_rel_deg_per_100m)
    assert d.by_length() == [] and d.by_speed() == []
    js = result.to_dict()
    assert js["sequences"]["short"]["kitti_drift"]["segments"] == 0
    assert js["sequences"]["short"]["kitti_drift"]["t_rel_percent"] is None
    assert js["pooled"]["kitti_drift"]["segments"] == 0
    assert result.sequences["short"].ate_raw["rmse"] > 0           # the other metrics are still there
    aligned = result.sequences["short"].ate_aligned                # a straight line cannot be Umeyama-aligned
    assert math.isnan(aligned["rmse"]) and aligned["count"] == 0 and "alignment not possible" in aligned["note"]


def test_speed_breakdown_uses_devkit_bins():
    gt = _straight(1001)                                           # 1 m/frame at 10 Hz: speed = L/(0.1 (L+2))
    pred = gt.copy()
    pred[:, :3, 3] *= 1.01
    bins = kitti_drift(gt, pred).by_speed()
    # 9.80..9.98 m/s: every segment is within |v - s| < 2 of both s = 8 and s = 10, and of no other bin
    assert [b["speed_mps"] for b in bins] == [8.0, 10.0]
    assert [b["segments"] for b in bins] == [len(_hand_segments(1001))] * 2
