"""Trajectory files: round trips, the real ORB-SLAM2 file, and one clear error per bad line."""

import numpy as np
import pytest

from admbench.errors import InputError
from admbench.eval.trajectory_io import load_ground_truth, read_kitti, read_trajectory, read_tum, write_kitti, write_tum
from admbench.geometry.se3 import euler_to_matrix, make_pose


def _poses(n=20, seed=0):
    rng = np.random.default_rng(seed)
    return make_pose(euler_to_matrix(rng.uniform(-3, 3, (n, 3))), rng.normal(0, 50, (n, 3)))


def test_kitti_and_tum_round_trip(tmp_path):
    poses = _poses()
    write_kitti(tmp_path / "a.txt", poses)
    np.testing.assert_allclose(read_kitti(tmp_path / "a.txt").poses, poses, atol=1e-10)
    stamps = np.arange(20) * 0.1 + 3.0
    write_tum(tmp_path / "b.tum", poses, stamps)
    traj = read_trajectory(tmp_path / "b.tum")
    np.testing.assert_allclose(traj.poses, poses, atol=1e-10)
    np.testing.assert_allclose(traj.timestamps, stamps)


def test_real_orb_slam2_file_is_accepted(real_fixtures):
    traj = read_kitti(real_fixtures / "evo_kitti00" / "KITTI_00_ORB.txt")
    assert traj.poses.shape == (4541, 4, 4)
    assert traj.poses[0, 1, 1] == pytest.approx(0.999999940)       # orthonormal only to ~1e-7


def _lines(tmp_path, bad_line: str, at: int = 3, name: str = "00.txt"):
    rows = [" ".join(f"{v:.9f}" for v in p[:3].ravel()) for p in _poses(6)]
    rows[at - 1] = bad_line
    path = tmp_path / name
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize("bad, problem", [
    ("1 0 0 0 0 1 0 0 0 0 1", "11 numbers, expected 12"),
    ("1 0 0 0 0 1 0 0 0 0 1 0 5", "13 numbers, expected 12"),
    ("1 0 0 0 0 1 0 nan 0 0 1 0", "NaN"),
    ("1 0 0 0 0 1 0 0 0 0 1.01 0", "not orthonormal"),
    ("1 0 0 0 0 1 0 0 0 0 -1 0", "not orthonormal"),               # a reflection, det = -1
    ("1 0 0 x 0 1 0 0 0 0 1 0", "not a number"),
])
def test_bad_kitti_line_names_file_and_line(tmp_path, bad, problem):
    path = _lines(tmp_path, bad, at=4)
    with pytest.raises(InputError, match=problem) as info:
        read_kitti(path)
    assert info.value.line == 4 and str(path) in str(info.value)


def test_tum_errors(tmp_path):
    path = tmp_path / "t.tum"
    path.write_text("# header\n0.0 1 2 3 0 0 0 1\n0.1 1 2 3 0 0 0 2\n")
    with pytest.raises(InputError, match="quaternion norm") as info:
        read_tum(path)
    assert info.value.line == 3
    path.write_text("0.0 1 2 3 0 0 0 1\n0.0 1 2 3 0 0 0 1\n")
    with pytest.raises(InputError, match="increasing"):
        read_tum(path)


def test_ground_truth_folder_names_sequences_by_relative_path(tmp_path):
    write_kitti(tmp_path / "poses" / "05.txt", _poses(5))
    write_kitti(tmp_path / "poses" / "Town05" / "FoggyNoon" / "dynamic.txt", _poses(7))
    gt = load_ground_truth(tmp_path / "poses")
    assert sorted(gt) == ["05", "Town05/FoggyNoon/dynamic"]
    assert len(gt["Town05/FoggyNoon/dynamic"]) == 7
    with pytest.raises(InputError, match="not found"):
        load_ground_truth(tmp_path / "nope")
