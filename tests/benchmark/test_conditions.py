"""Each condition is seeded per frame (the same frame degrades the same way in any window and for any method),
changes only the sensors it names, moves the data more at each heavier severity, and keeps LiDAR normals
consistent with the degraded points."""

from __future__ import annotations

import numpy as np
import pytest

from admbench.degrade import conditions
from admbench.degrade.lidar import filled, image_points, with_normals
from admbench.errors import ConfigError
from tests.benchmark.helpers import N_FRAMES, context, window

FRAMES = np.arange(1, 12)
DEGRADING = [c for c, cond in conditions.CONDITIONS.items() if c != conditions.CLEAN and not cond.scene]


def _apply(name, severity, seed=0, frames=FRAMES):
    ctx, raw = context(seed), window(frames)
    return raw, {s: conditions.apply(name, severity, s, raw[s].copy(), frames, ctx) for s in raw}


def _scan_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric mean nearest-point distance (m) between two scans, plus the fraction of points lost."""
    from scipy.spatial import cKDTree

    pa, pb = image_points(a), image_points(b)
    if len(pb) == 0:
        return 100.0
    d = cKDTree(pb).query(pa)[0].mean() + cKDTree(pa).query(pb)[0].mean()
    return float(d + 1 - len(pb) / len(pa))


def _moved(name, severity, seed=0) -> float:
    """How far the condition moves its sensors' data: for scans the distance between the point clouds, for
    images and IMU samples the mean |change|; plus the fraction of frames masked."""
    raw, out = _apply(name, severity, seed)
    change = sum(float(np.abs(out[s] - raw[s]).mean()) for s in ("rgb", "imu"))
    change += sum(_scan_distance(a, b) for a, b in zip(raw["lidar"], out["lidar"]))
    masks = [conditions.masked_frames(name, severity, s, context(seed)) for s in raw]
    return change + sum(float(m.mean()) for m in masks if m is not None)


@pytest.mark.parametrize("name", DEGRADING)
def test_changes_only_its_own_sensors_and_is_seeded(name):
    cond = conditions.get(name)
    raw, out = _apply(name, "moderate")
    again = _apply(name, "moderate")[1]
    for sensor in raw:
        np.testing.assert_array_equal(out[sensor], again[sensor])           # same seed: same data
        if sensor not in cond.operations:
            np.testing.assert_array_equal(out[sensor], raw[sensor])
        else:
            assert not np.array_equal(out[sensor], raw[sensor]), (name, sensor)
    if cond.masked:
        for sensor in raw:
            mask = conditions.masked_frames(name, "moderate", sensor, context())
            assert (mask is not None) == (sensor in cond.masked)
            if mask is not None:
                assert 0 < mask.sum() < N_FRAMES
                if name == "lidar-outage":                     # one span; the scans of frames 0 and last stay
                    assert not mask[0] and not mask[-1]


@pytest.mark.parametrize("name", DEGRADING)
def test_heavier_severity_moves_the_data_more(name):
    light, moderate, heavy = (_moved(name, s) for s in conditions.SEVERITIES)
    assert 0 < light < moderate < heavy, (name, light, moderate, heavy)


@pytest.mark.parametrize("name", DEGRADING)
def test_another_seed_draws_another_degradation_where_the_condition_says_it_draws(name):
    """`Condition.draws` is true exactly where a condition seed changes the data (a condition that draws nothing
    is run at one seed: its ± would otherwise repeat one value per condition seed)."""
    a = _apply(name, "moderate", seed=0)[1]
    b = _apply(name, "moderate", seed=1)[1]
    masks = [(conditions.masked_frames(name, "moderate", s, context(0)),
              conditions.masked_frames(name, "moderate", s, context(1))) for s in a]
    differs = any(not np.array_equal(a[s], b[s]) for s in a) or \
        any(m0 is not None and not np.array_equal(m0, m1) for m0, m1 in masks)
    assert differs == conditions.get(name).draws, name


@pytest.mark.parametrize("name", [c for c in DEGRADING if "lidar" in conditions.get(c).operations])
def test_a_frame_degrades_alike_in_any_window(name):
    """Frame 5 read in a window starting at 2 and in one starting at 5: the same degraded scan (KISS-ICP reads
    frames one at a time, the model in windows; both must see one scan)."""
    ctx = context()
    w1 = conditions.apply(name, "moderate", "lidar", window(np.arange(2, 8))["lidar"], np.arange(2, 8), ctx)
    w2 = conditions.apply(name, "moderate", "lidar", window(np.arange(5, 6))["lidar"], np.arange(5, 6), ctx)
    np.testing.assert_array_equal(w1[3], w2[0])


@pytest.mark.parametrize("name", [c for c in DEGRADING if "lidar" in conditions.get(c).operations])
def test_lidar_normals_are_recomputed_from_the_degraded_points(name):
    _, out = _apply(name, "heavy")
    for frame in out["lidar"]:
        np.testing.assert_array_equal(frame, with_normals(frame[3:6]))
        assert not frame[:3, ~filled(frame[3:6])].any()                   # no normal where there is no point
        assert len(image_points(frame)) == int(filled(frame[3:6]).sum())  # KISS-ICP's points: the filled pixels


def test_range_cut_and_beam_loss_remove_what_they_say():
    raw, out = _apply("lidar-range", "heavy")
    r = np.linalg.norm(out["lidar"][:, 3:6], axis=1)
    assert r.max() <= conditions.get("lidar-range").levels["heavy"] and (r > 0).any()
    _, beams = _apply("lidar-beams", "moderate")
    rows_empty = ~beams["lidar"][:, 3:6].any(axis=(1, 3))                 # (frames, rings)
    assert (rows_empty == rows_empty[0]).all()                             # the same rings on every frame
    assert rows_empty[0].sum() == round(0.5 * 16)


def test_spatial_misalignment_rotates_by_its_angle():
    _, out = _apply("spatial-misalign", "heavy")
    imu_raw = window(FRAMES)["imu"]
    a, b = imu_raw[1:, :, 3:].reshape(-1, 3), out["imu"][1:, :, 3:].reshape(-1, 3)
    cos = (a * b).sum(1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
    angles = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    assert angles.max() <= 3.0 + 1e-3 and angles.max() > 0.5              # a 3° rotation moves no vector more


def test_unknown_names_are_config_errors():
    with pytest.raises(ConfigError, match="unknown condition 'fog'"):
        conditions.parse_conditions("lidar-range,fog")
    with pytest.raises(ConfigError, match="unknown severity 'extreme'"):
        conditions.parse_severities("light,extreme")
    assert conditions.parse_conditions("imu-noise")[0] == conditions.CLEAN
    assert conditions.parse_severities("heavy,light") == ["light", "heavy"]


def test_a_scene_condition_runs_only_with_its_store_and_at_one_level():
    assert conditions.get("tunnel").scene and set(conditions.get("tunnel").sensors) >= {"lidar", "rgb", "imu"}
    assert "tunnel" not in conditions.parse_conditions(None)                   # no store given: not run
    assert "tunnel" in conditions.parse_conditions(None, {"tunnel": "t.zarr"})
    with pytest.raises(ConfigError, match="give --scene tunnel=STORE"):
        conditions.parse_conditions("tunnel")
    assert conditions.severities_of("tunnel", ["light", "heavy"]) == ["-"]
    assert conditions.severities_of("imu-bias", ["light", "heavy"]) == ["light", "heavy"]
    assert conditions.parse_scenes(["tunnel=a/b.zarr"]) == {"tunnel": "a/b.zarr"}
    for bad, message in ((["tunnel"], "expects NAME=STORE"), (["fog=x.zarr"], "not a scene condition"),
                         (["lidar-range=x.zarr"], "not a scene condition"),
                         (["tunnel=a", "tunnel=b"], "given twice")):
        with pytest.raises(ConfigError, match=message):
            conditions.parse_scenes(bad)
