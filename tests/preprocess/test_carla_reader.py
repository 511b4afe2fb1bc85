"""CARLA-Loc reader on a tiny fake town: layout, conventions, clocks, splits and bad inputs."""

from __future__ import annotations

import pickle
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from carla_fake_town import lidar_scan, make_fake_carla  # noqa: E402

from admbench.errors import AdmbenchError, InputError  # noqa: E402
from admbench.geometry.se3 import matrix_to_euler  # noqa: E402
from admbench.preprocess.readers.carla_loc import (
    check_split_leakage,  # noqa: E402
    open_carla_loc,  # noqa: E402
)
from admbench.preprocess.readers.carla_loc.conventions import (  # noqa: E402
    MIRROR_Y,
    carla_poses_to_right_handed,
    carla_rotation_matrix,
)
from admbench.preprocess.readers.carla_loc.geometry import estimate_lidar_geometry  # noqa: E402


@pytest.fixture(scope="module")
def fake_root(tmp_path_factory):
    return make_fake_carla(tmp_path_factory.mktemp("carla"), weathers=("ClearNoon", "FoggyNoon"),
                           dynamics=("static", "dynamic"))


def _pkl(path):
    return pickle.loads(Path(path).read_bytes())


def test_groups_conditions_and_split(fake_root):
    spec = open_carla_loc(fake_root)
    names = [s.name for s in spec]
    assert names == [f"{t}/{w}/{d}" for t in ("Town01", "Town05") for w in ("ClearNoon", "FoggyNoon")
                     for d in ("static", "dynamic")]
    assert spec.attrs["splits"]["test"] == [n for n in names if n.startswith("Town05/")]
    assert spec.attrs["splits"]["train"] == [n for n in names if n.startswith("Town01/")]
    a = spec.sources[-1].attrs()
    assert a["conditions"] == {"town": "Town05", "weather": "FoggyNoon", "dynamics": "dynamic"}
    assert a["split"] == "test" and a["frame_count"] == 20
    assert a["rates_hz"] == {"imu": 100.0, "gt": 100.0, "lidar": 10.0, "rgb": 10.0, "radar": 10.0}
    assert "imu{acc(210,3)float64" in spec.attrs["common_data_layout"]["Town01"]


def test_leakage_check_flags_a_town_in_both_splits():
    assert check_split_leakage({"train": ["Town01/ClearNoon/static"], "test": ["Town05/ClearNoon/static"]}) == []
    assert check_split_leakage({"train": ["Town05/ClearNoon/static"], "test": ["Town05/FoggyNoon/static"]}) == \
        ["town Town05 is in splits test, train"]


def test_left_turn_after_conversion_has_positive_gyro_z_and_increasing_yaw(fake_root):
    seq = open_carla_loc(fake_root, towns=["Town01"], weathers=["ClearNoon"], dynamics=["static"]).sources[0]
    raw = _pkl(fake_root / "Town01" / "common_data.pkl")
    assert raw["imu"]["gyro"][-1, 2] < 0  # CARLA: a left turn is a negative yaw rate
    frames = [seq.frame(k) for k in range(len(seq))]
    yaw = np.unwrap([matrix_to_euler(f.pose[:3, :3])[2] for f in frames])
    np.testing.assert_allclose(frames[0].pose, np.eye(4), atol=1e-12)  # rebased
    turning = [f for f in frames[1:] if f.time > 2.0 + 0.8 + 0.1]
    assert all(f.imu_valid and np.all(f.imu[:, 2] > 0.29) for f in turning)
    assert np.all(np.diff(yaw[-8:]) > 0.02)
    # the ego drives forward (+x) and curves to the left (+y)
    assert frames[-1].pose[0, 3] > 5 and frames[-1].pose[1, 3] > 0.1
    # centripetal acceleration points left, gravity up
    assert np.all(turning[-1].imu[:, 4] > 1.4) and np.allclose(turning[-1].imu[:, 5], 9.81)


def test_points_radar_and_image_are_converted(fake_root):
    seq = open_carla_loc(fake_root, towns=["Town01"], weathers=["ClearNoon"], dynamics=["static"]).sources[0]
    f = seq.frame(3)
    raw_pts = _pkl(fake_root / "Town01/lidar/static/3.pkl")
    np.testing.assert_array_equal(f.points[:, 1], -raw_pts[:, 1])
    np.testing.assert_array_equal(f.points[:, [0, 2, 3]], raw_pts[:, [0, 2, 3]])
    raw_rad = _pkl(fake_root / "Town01/radar/static/3.pkl")
    np.testing.assert_array_equal(f.radar[:, 1], -raw_rad[:, 1])
    np.testing.assert_array_equal(f.radar[:, [0, 2, 3]], raw_rad[:, [0, 2, 3]])
    assert f.rgb.dtype == np.uint8 and f.rgb.shape == (6, 8, 3)
    assert tuple(f.rgb[1, 1]) == (0, 0, 200) and f.rgb[0, 0, 0] == 3  # RGB order, image k for frame k


def test_imu_warmup_dropped_and_windows_span_the_frame_interval(fake_root):
    spec = open_carla_loc(fake_root, towns=["Town01"], weathers=["ClearNoon"], dynamics=["static"])
    seq = spec.sources[0]
    assert np.abs(seq.town.imu[:, 3:]).max() < 20  # the 400/900 m/s² spike of sample 1 is gone
    assert seq.town.imu_time[0] == pytest.approx(_pkl(fake_root / "Town01/common_data.pkl")["imu"]["timestamp"][2])
    f0, f5 = seq.frame(0), seq.frame(5)
    assert not f0.imu_valid and not f0.imu.any()
    assert f5.imu.shape == (16, 6) and f5.imu.dtype == np.float32 and f5.imu_valid


def test_weather_lidar_is_preferred_when_present(tmp_path):
    root = make_fake_carla(tmp_path, towns=("Town02",), weather_lidar=True)
    seq = open_carla_loc(root).sources[0]
    assert seq.attrs()["lidar_source"] == "weather"
    assert len(seq.frame(0).points) == len(lidar_scan()[::2])


def test_lidar_geometry_is_estimated_from_elevations_even_with_silent_beams():
    est = estimate_lidar_geometry([lidar_scan(channels=32, step_deg=1.0, drop=(5, 6, 20))])
    assert est["channels"] == 32 and est["width"] == 360
    assert est["beam_fov_up"] == pytest.approx(10.0, abs=0.01)
    assert est["beam_fov_down"] == pytest.approx(-30.0, abs=0.01)
    half = 40.0 / 31 / 2  # projection FOV: beams in the middle of their rows
    assert (est["fov_up"] == pytest.approx(10.0 + half, abs=0.01)
            and est["fov_down"] == pytest.approx(-30 - half, abs=0.01))


def test_rotation_conversion_is_the_y_mirror_of_carlas_matrix():
    rng = np.random.default_rng(3)
    pyr = rng.uniform(-60, 60, (20, 3))
    loc = rng.uniform(-100, 100, (20, 3))
    poses = carla_poses_to_right_handed(loc, pyr)
    np.testing.assert_allclose(poses[:, :3, :3], MIRROR_Y @ carla_rotation_matrix(pyr) @ MIRROR_Y, atol=1e-12)
    # CARLA's Transform::GetMatrix, written out for one rotation
    p, y, r = np.radians(pyr[0])
    cp, sp, cy, sy, cr, sr = np.cos(p), np.sin(p), np.cos(y), np.sin(y), np.cos(r), np.sin(r)
    carla = np.array([[cp * cy, cy * sp * sr - sy * cr, -cy * sp * cr - sy * sr],
                      [cp * sy, sy * sp * sr + cy * cr, -sy * sp * cr + cy * sr],
                      [sp, -cp * sr, cp * cr]])
    np.testing.assert_allclose(carla_rotation_matrix(pyr[0]), carla, atol=1e-12)
    np.testing.assert_allclose(poses[:, :3, 3], loc * [1, -1, 1])


# --------------------------------------------------------------------------------------- bad inputs

def test_missing_town_folder(fake_root):
    with pytest.raises(InputError, match=r"missing town folder\(s\) Town03; towns present: Town01, Town05"):
        open_carla_loc(fake_root, towns=["Town03"])


def test_image_timestamp_count_mismatch(tmp_path):
    root = make_fake_carla(tmp_path, towns=("Town01",))
    (root / "Town01/ClearNoon/static/stereo_l/19.png").unlink()
    with pytest.raises(InputError) as err:
        open_carla_loc(root)
    msg = str(err.value)
    assert "stereo_l" in msg and "19 rgb files but 20 timestamps" in msg and "--count-mismatch trim" in msg
    spec = open_carla_loc(root, count_mismatch="trim")
    assert len(spec.sources[0]) == 19 and any("trimmed to 19" in w for w in spec.warnings)


def test_lidar_with_five_columns_names_file_and_frame(tmp_path):
    root = make_fake_carla(tmp_path, towns=("Town01",))
    bad = root / "Town01/lidar/static/7.pkl"
    bad.write_bytes(pickle.dumps(np.zeros((100, 5), np.float32)))
    seq = open_carla_loc(root).sources[0]
    with pytest.raises(InputError) as err:
        seq.frame(7)
    assert str(bad) in str(err.value) and "frame 7" in str(err.value) and "(100, 5)" in str(err.value)


def test_nan_in_imu(tmp_path):
    root = make_fake_carla(tmp_path, towns=("Town01",))
    common = _pkl(root / "Town01/common_data.pkl")
    common["imu"]["gyro"][57, 1] = np.nan
    (root / "Town01/common_data.pkl").write_bytes(pickle.dumps(common))
    with pytest.raises(InputError, match=r"common_data.pkl: imu.gyro has a non-finite value \(NaN/inf\) at sample 57"):
        open_carla_loc(root)


def test_missing_key_lists_keys_and_the_option(tmp_path):
    root = make_fake_carla(tmp_path, towns=("Town01",))
    common = _pkl(root / "Town01/common_data.pkl")
    common["ground_truth"] = common.pop("gt")
    (root / "Town01/common_data.pkl").write_bytes(pickle.dumps(common))
    with pytest.raises(InputError) as err:
        open_carla_loc(root)
    msg = str(err.value)
    assert "no key 'gt'" in msg and "ground_truth{timestamp" in msg and "--gt-key NAME" in msg
    assert len(open_carla_loc(root, keys={"gt": "ground_truth"}).sources) == 1


def test_missing_radar_folder_names_the_option(tmp_path):
    root = make_fake_carla(tmp_path, towns=("Town01",))
    (root / "Town01/radar").rename(root / "Town01/radar_points")
    with pytest.raises(InputError, match=r"radar_points.*--radar-dir NAME"):
        open_carla_loc(root)
    assert len(open_carla_loc(root, keys={"radar_dir": "radar_points"}).sources) == 1
    assert open_carla_loc(root, sensors=("lidar", "imu")).sources[0].frame(1).radar is None


def test_handedness_mismatch_is_an_error_with_options(tmp_path):
    root = make_fake_carla(tmp_path, towns=("Town01",))
    common = _pkl(root / "Town01/common_data.pkl")
    common["imu"]["gyro"][:, 2] *= -1  # gyro stored right-handed, ground truth left-handed
    (root / "Town01/common_data.pkl").write_bytes(pickle.dumps(common))
    with pytest.raises(InputError, match=r"disagree in sign.*--flip-gyro.*--handedness-check warn"):
        open_carla_loc(root)
    spec = open_carla_loc(root, handedness_check="warn")
    assert any("disagree in sign" in w for w in spec.warnings)
    fixed = open_carla_loc(root, flip_gyro=True).sources[0]
    assert fixed.attrs()["handedness"]["correlation"] > 0.9


def test_malicious_common_data_is_refused(tmp_path):
    import os

    class Evil:
        def __reduce__(self):
            return (os.system, (f"touch {tmp_path / 'ran'}",))

    root = make_fake_carla(tmp_path, towns=("Town01",), common_overrides={"gnss": Evil()})
    with pytest.raises(InputError, match="refusing to unpickle"):
        open_carla_loc(root)
    assert not (tmp_path / "ran").exists()


def test_non_increasing_timestamps_and_missing_root(tmp_path):
    with pytest.raises(InputError, match="root folder does not exist"):
        open_carla_loc(tmp_path / "nope")
    root = make_fake_carla(tmp_path, towns=("Town01",))
    common = _pkl(root / "Town01/common_data.pkl")
    common["lidar"]["timestamp"][5] = common["lidar"]["timestamp"][4]
    (root / "Town01/common_data.pkl").write_bytes(pickle.dumps(common))
    with pytest.raises(InputError, match="lidar.timestamp does not increase at sample 5"):
        open_carla_loc(root)
    with pytest.raises(AdmbenchError):
        open_carla_loc(root, sensors=("lidar", "sonar"))


def test_extrinsics_from_sensor_config_are_converted_and_bad_entries_reported(tmp_path):
    import yaml

    root = make_fake_carla(tmp_path, towns=("Town01",))
    (root / "Town01/sensor_config.yaml").write_text(yaml.safe_dump({
        "lidar": {"channels": 16},
        "extrinsics": {"lidar": {"location": [0.0, 0.5, 2.4], "rotation": [0.0, 90.0, 0.0]},
                       "radar": {"x": 2.3, "y": 0.1, "z": 1.0, "roll": 0.0, "pitch": 0.0, "yaw": 0.0},
                       "cam": {"xyz": [1, 2, 3]}, "height": 0.5}}))
    spec = open_carla_loc(root)
    t = np.array(spec.sources[0].attrs()["extrinsics"]["T_body_lidar"])
    np.testing.assert_allclose(t[:3, 3], [0.0, -0.5, 2.4])
    np.testing.assert_allclose(t[:3, 0], [0.0, -1.0, 0.0], atol=1e-12)  # CARLA yaw +90 (right) = facing -y
    ext = spec.sources[0].attrs()["extrinsics"]
    np.testing.assert_allclose(np.array(ext["T_body_radar"])[:3, 3], [2.3, -0.1, 1.0])
    assert ext["height"] == 0.5 and "T_body_cam" not in ext
    assert any("extrinsics.cam" in w for w in spec.warnings)
    assert spec.attrs["lidar_geometry"]["channels"] == 16 and not any("differ" in w for w in spec.warnings)
