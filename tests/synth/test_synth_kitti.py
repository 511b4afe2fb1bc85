"""Synthetic KITTI: real layout (pykitti reads it), determinism, and physical consistency of the sensors."""

from __future__ import annotations

import filecmp
from pathlib import Path

import numpy as np
import open3d as o3d
import pykitti
import pytest

from admbench.errors import InputError
from admbench.geometry.se3 import euler_to_matrix, invert, so3_geodesic
from admbench.synth import generate_kitti
from admbench.synth.kitti import KittiSynthOptions, scene
from admbench.synth.kitti_calib import build_calib
from admbench.synth.world import WorldOptions

SMALL = dict(frames=24, image_size=(160, 48), lidar_beams=32, lidar_columns=512)
STATIC_WORLD = WorldOptions(moving_per_km=0.0)


@pytest.fixture(scope="module")
def drive(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("kitti") / "synth"
    generate_kitti(out, seed=7, world=STATIC_WORLD, **SMALL)
    return out


def _all_files(root: Path) -> list[Path]:
    return sorted(p.relative_to(root) for p in root.rglob("*") if p.is_file())


def test_pykitti_reads_odometry_and_raw(drive):
    odo = pykitti.odometry(drive / "odometry" / "dataset", "00")
    assert len(odo) == SMALL["frames"] == len(odo.poses) == len(odo.velo_files) == len(odo.cam2_files)
    assert np.allclose(odo.poses[0], np.eye(4), atol=1e-9)
    scan = odo.get_velo(5)
    assert scan.shape[1] == 4 and 0.0 <= scan[:, 3].min() and scan[:, 3].max() < 1.0
    assert np.array(odo.get_cam2(5)).shape == (48, 160, 3)
    sync = pykitti.raw(drive / "raw", "2011_10_03", "0001")
    assert len(sync) == len(sync.oxts) == len(sync.velo_files) == len(sync.cam2_files) == SMALL["frames"]
    # Odometry Tr and the raw calibration chain give the same LiDAR -> cam0 transform.
    assert np.allclose(sync.calib.T_cam0_velo, odo.calib.T_cam0_velo, atol=1e-6)
    extract = pykitti.raw(drive / "raw", "2011_10_03", "0001", dataset="extract")
    dt = np.diff([t.timestamp() for t in extract.timestamps])
    assert np.allclose(dt, 0.01, atol=2e-6)   # 100 Hz (datetime keeps microseconds)
    assert len(extract.oxts[0].packet) == 30
    lines = (drive / "odometry" / "mapping.txt").read_text().splitlines()
    assert lines[0].split() == ["Nr.", "Sequence", "name", "Start", "End"]
    assert lines[1] == f"00: 2011_10_03_drive_0001 000000 {SMALL['frames'] - 1:06d}"


def test_sync_oxts_is_nearest_extract_sample_and_frame_time_is_velodyne_time(drive):
    d = drive / "raw" / "2011_10_03"
    velo = (d / "2011_10_03_drive_0001_sync" / "velodyne_points" / "timestamps.txt").read_text().splitlines()
    start = (d / "2011_10_03_drive_0001_sync" / "velodyne_points" / "timestamps_start.txt").read_text().splitlines()
    sec = lambda s: float(s[11:13]) * 3600 + float(s[14:16]) * 60 + float(s[17:])  # noqa: E731
    t_velo = np.array([sec(s) for s in velo])
    t_ext = np.array([sec(s)
                      for s in (d / "2011_10_03_drive_0001_extract/oxts/timestamps.txt").read_text().splitlines()])
    t_sync = np.array([sec(s) for s in (d / "2011_10_03_drive_0001_sync/oxts/timestamps.txt").read_text().splitlines()])
    assert np.allclose(np.diff(t_velo), 0.1036, atol=1e-9)
    assert np.allclose(t_velo - np.array([sec(s) for s in start]), 0.1036 / 2, atol=1e-9)
    nearest = t_ext[np.abs(t_ext[None] - t_velo[:, None]).argmin(axis=1)]
    assert np.allclose(t_sync, nearest, atol=1e-9)
    times = np.loadtxt(drive / "odometry/dataset/sequences/00/times.txt")
    assert np.allclose(times, t_velo - t_velo[0], atol=1e-5)


def test_same_seed_is_byte_identical_whatever_the_worker_count_and_other_seed_differs(drive, tmp_path):
    again = tmp_path / "again"
    generate_kitti(again, seed=7, world=STATIC_WORLD, workers=2, **SMALL)   # the fixture ran in one process
    files = _all_files(drive)
    assert files == _all_files(again)
    match, mismatch, errors = filecmp.cmpfiles(drive, again, [str(f) for f in files], shallow=False)
    assert not mismatch and not errors
    other = tmp_path / "other"
    generate_kitti(other, seed=8, world=STATIC_WORLD, **SMALL)
    a = np.fromfile(drive / "odometry/dataset/sequences/00/velodyne/000000.bin", np.float32)
    b = np.fromfile(other / "odometry/dataset/sequences/00/velodyne/000000.bin", np.float32)
    assert a.shape != b.shape or not np.array_equal(a, b)
    assert ((drive / "odometry/dataset/poses/00.txt").read_text()
            != (other / "odometry/dataset/poses/00.txt").read_text())


def _extract(drive):
    return pykitti.raw(drive / "raw", "2011_10_03", "0001", dataset="extract")


def test_oxts_poses_reproduce_ground_truth(drive):
    """pykitti's OXTS poses, taken through the calibration, give poses/00.txt.

    Tolerance: sync OXTS is the nearest 100 Hz sample, up to 5 ms from the frame time; at <= 15 m/s
    that is <= 7.5 cm and <= 0.5 rad/s * 5 ms = 2.5 mrad of heading. With the extract stream we
    interpolate to the frame time instead and the rest is print precision (1e-6).
    """
    sync = pykitti.raw(drive / "raw", "2011_10_03", "0001")
    gt = pykitti.odometry(drive / "odometry" / "dataset", "00").poses
    T_cam0_imu = sync.calib.T_cam0_imu
    T = np.array([o.T_w_imu for o in sync.oxts])
    est = T_cam0_imu @ invert(T[0]) @ T @ np.linalg.inv(T_cam0_imu)
    rel = invert(est[0]) @ est
    assert np.abs(rel[:, :3, 3] - np.array(gt)[:, :3, 3]).max() < 0.15  # two 7.5 cm offsets (frame 0 and k)
    assert so3_geodesic(rel[:, :3, :3], np.array(gt)[:, :3, :3]).max() < 5e-3


def _integrate_window(pk, j0: int, n: int):
    """Strapdown integration of the OXTS accelerometer/gyro over n samples from the true state at j0."""
    g = np.array([0.0, 0.0, -9.81])
    R = pk[j0].T_w_imu[:3, :3].copy()
    p = pk[j0].T_w_imu[:3, 3].copy()
    v = np.array([pk[j0].packet.ve, pk[j0].packet.vn, pk[j0].packet.vu])
    dt = 0.01
    for j in range(j0, j0 + n):
        a0 = np.array([pk[j].packet.ax, pk[j].packet.ay, pk[j].packet.az])
        a1 = np.array([pk[j + 1].packet.ax, pk[j + 1].packet.ay, pk[j + 1].packet.az])
        w0 = np.array([pk[j].packet.wx, pk[j].packet.wy, pk[j].packet.wz])
        w1 = np.array([pk[j + 1].packet.wx, pk[j + 1].packet.wy, pk[j + 1].packet.wz])
        wm = 0.5 * (w0 + w1) * dt
        ang = np.linalg.norm(wm)
        K = np.array([[0, -wm[2], wm[1]], [wm[2], 0, -wm[0]], [-wm[1], wm[0], 0]])
        dR = (np.eye(3) + (np.sin(ang) / ang if ang > 0 else 1) * K
              + ((1 - np.cos(ang)) / ang**2 if ang > 0 else 0.5) * K @ K)
        R1 = R @ dR
        acc0, acc1 = R @ a0 + g, R1 @ a1 + g
        p = p + v * dt + (2 * acc0 + acc1) / 6 * dt**2
        v = v + 0.5 * (acc0 + acc1) * dt
        R = R1
    return R, p


def test_integrated_imu_and_oxts_velocity_reproduce_motion_over_one_second(drive):
    """Integrating the 100 Hz IMU (OXTS a, w) for 1 s from the true state lands on the true pose.

    Tolerance: the initial accelerometer bias has sigma 0.02 m/s^2 per axis, so 4 sigma gives
    0.5 * 0.08 * 1^2 = 4 cm; white noise adds ~1 mm and gyro bias (4 sigma 0.8 mrad/s) tilts
    gravity by < 1 mrad -> < 5 mm: 6 cm position, 3 mrad attitude (0.8 mrad bias + 0.2 mrad noise
    + integration). Velocities (vn, ve, vu) are noise free: trapezoidal integration over 1 s at
    100 Hz errs by dt^2/12 * jerk < 1e-4 m, so 5 mm covers print precision.
    """
    pk = _extract(drive).oxts
    n = 100
    for j0 in (0, len(pk) - n - 1):
        R, p = _integrate_window(pk, j0, n)
        assert np.linalg.norm(p - pk[j0 + n].T_w_imu[:3, 3]) < 0.06
        assert so3_geodesic(R, pk[j0 + n].T_w_imu[:3, :3]) < 3e-3
        vel = np.array([[o.packet.ve, o.packet.vn, o.packet.vu] for o in pk[j0:j0 + n + 1]])
        disp = np.sum(0.5 * (vel[1:] + vel[:-1]) * 0.01, axis=0)
        assert np.linalg.norm(disp - (pk[j0 + n].T_w_imu[:3, 3] - pk[j0].T_w_imu[:3, 3])) < 5e-3
        # The body-frame accelerations at rest-level read gravity on +z, as in real OXTS data.
        assert 8.5 < np.mean([o.packet.az for o in pk[j0:j0 + n]]) < 11.0
        # af/al/au is (ax, ay, az) rotated by roll and pitch into the heading frame.
        o = pk[j0].packet
        Rrp = euler_to_matrix(np.array([o.roll, o.pitch, 0.0]))
        assert np.allclose(Rrp @ [o.ax, o.ay, o.az], [o.af, o.al, o.au], atol=1e-9)


def test_lidar_points_lie_on_scene_surfaces_through_ground_truth_poses(drive):
    """Compensated scans mapped with poses/00.txt and Tr land on the mesh; raw scans do not when moving.

    Tolerance: range noise sigma 2 cm -> 98 % of points within 6 cm (3 sigma); float32 storage
    and print precision of the poses are far below that.
    """
    opts = KittiSynthOptions(seed=7, world=STATIC_WORLD, **SMALL)
    calib = build_calib(opts.image_size)
    traj, world, _ = scene(opts, "00", calib)
    odo = pykitti.odometry(drive / "odometry" / "dataset", "00")
    Tr = odo.calib.T_cam0_velo
    T_w_cam0_0 = traj.pose(np.array([0.0]))[0] @ np.linalg.inv(calib.T_cam0_imu)
    mesh = o3d.t.geometry.RaycastingScene()
    mesh.add_triangles(o3d.core.Tensor(world.static.vertices), o3d.core.Tensor(world.static.triangles))
    speed = np.linalg.norm(traj.pos(np.arange(SMALL["frames"]) * 0.1036, 1), axis=1)
    k = int(np.argmax(speed))
    assert speed[k] > 2.0
    mean_dist = {}
    for name, scan in (("odometry", odo.get_velo(k)),
                       ("raw", pykitti.raw(drive / "raw", "2011_10_03", "0001").get_velo(k))):
        T = T_w_cam0_0 @ odo.poses[k] @ Tr
        pts = scan[:, :3] @ T[:3, :3].T + T[:3, 3]
        dist = mesh.compute_distance(o3d.core.Tensor(pts.astype(np.float32))).numpy()
        mean_dist[name] = dist.mean()
        if name == "odometry":
            assert np.mean(dist < 0.06) > 0.98
    # Raw scans are distorted: the sensor moves up to v * T/2 = v * 0.05 m during each half sweep.
    assert mean_dist["raw"] > 2 * mean_dist["odometry"], mean_dist


def test_scan_statistics_match_real_kitti(real_fixtures, tmp_path):
    """Full-size HDL-64E scans: point count and range quantiles within 10 % / 25 % of the real seq 00 scans."""
    real = []
    for f in sorted((real_fixtures / "kitti_odom_seq00_velodyne/sequences/00/velodyne").glob("*.bin")):
        real.append(np.fromfile(f, np.float32).reshape(-1, 4))
    out = tmp_path / "full"
    generate_kitti(out, frames=2, seed=3, image_size=(32, 16))
    synth = [np.fromfile(f, np.float32).reshape(-1, 4)
             for f in sorted((out / "odometry/dataset/sequences/00/velodyne").glob("*.bin"))]
    n_real, n_syn = np.mean([len(s) for s in real]), np.mean([len(s) for s in synth])
    assert abs(n_syn - n_real) / n_real < 0.10
    q = [25, 50, 75]
    r_real = np.percentile(np.concatenate([np.linalg.norm(s[:, :3], axis=1) for s in real]), q)
    r_syn = np.percentile(np.concatenate([np.linalg.norm(s[:, :3], axis=1) for s in synth]), q)
    assert np.all(np.abs(r_syn - r_real) / r_real < 0.25), (r_syn, r_real)
    r_max = np.linalg.norm(synth[0][:, :3], axis=1).max()
    assert 70 < r_max < 85  # real scans end at ~80 m
    z = np.concatenate([s[:, 2] for s in synth])
    assert abs(np.median(z[z < -1.0]) - np.median(np.concatenate([s[:, 2] for s in real])[
        np.concatenate([s[:, 2] for s in real]) < -1.0])) < 0.15  # ground ~1.73 m below the sensor
    i_real, i_syn = np.mean([s[:, 3].mean() for s in real]), np.mean([s[:, 3].mean() for s in synth])
    assert abs(i_syn - i_real) < 0.1


def test_follows_a_given_pose_file(real_fixtures, tmp_path):
    src = real_fixtures / "kitti_odom_gt_poses" / "05.txt"
    out = tmp_path / "follow"
    generate_kitti(out, frames=12, trajectory=src, image_size=(32, 16), lidar_beams=16, lidar_columns=128)
    got = np.array(pykitti.odometry(out / "odometry" / "dataset", "00").poses)
    ref = np.loadtxt(src, max_rows=12).reshape(-1, 3, 4)
    # The smoothing spline removes GT jitter (~1 cm); the path itself is kept.
    assert np.abs(got[:, :3, 3] - ref[:, :3, 3]).max() < 0.05


def test_bad_inputs_are_clear_errors_and_leave_nothing(tmp_path):
    bad = tmp_path / "poses.txt"
    bad.write_text("1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0\n")
    with pytest.raises(InputError, match=r"poses.txt, line 2: expected 12 numbers"):
        generate_kitti(tmp_path / "o1", frames=2, trajectory=bad, image_size=(32, 16))
    assert not (tmp_path / "o1").exists() and not (tmp_path / "o1.partial").exists()
    with pytest.raises(InputError, match="two digits"):
        generate_kitti(tmp_path / "o2", sequences=("5",), frames=2)
    with pytest.raises(InputError, match="workers must be at least 1"):
        generate_kitti(tmp_path / "o3", frames=2, workers=0)
    assert not (tmp_path / "o3").exists() and not (tmp_path / "o3.partial").exists()
    full = tmp_path / "full"
    full.mkdir()
    (full / "x").write_text("x")
    with pytest.raises(InputError, match="not empty"):
        generate_kitti(full, frames=2)


def test_a_failing_frame_worker_fails_the_run_and_leaves_nothing(tmp_path, monkeypatch):
    # A frame that cannot be written (its folder replaced by a file) must stop the run in a worker process too.
    from admbench.synth import parallel

    out = tmp_path / "broken"
    real_map = parallel.FramePool.map

    def sabotage(self, progress=None):
        velodyne = next((tmp_path).rglob("sequences/00/velodyne"))
        velodyne.rename(velodyne.with_name("velodyne_moved"))
        velodyne.write_text("not a folder")
        return real_map(self, progress)

    monkeypatch.setattr(parallel.FramePool, "map", sabotage)
    with pytest.raises(Exception, match="velodyne"):
        generate_kitti(out, seed=1, workers=2, **SMALL)
    assert not out.exists() and not out.with_name("broken.partial").exists()


def _count_renders(monkeypatch, real_call) -> list[int]:
    """Record the frames rendered from now on (``real_call``: the unpatched frame writer)."""
    from admbench.synth import kitti

    rendered: list[int] = []

    def counting(self, k):
        rendered.append(k)
        return real_call(self, k)

    monkeypatch.setattr(kitti._FrameWriter, "__call__", counting)
    return rendered


def test_ctrl_c_keeps_the_stage_and_the_same_request_resumes_to_identical_bytes(drive, tmp_path, monkeypatch):
    from admbench.synth import kitti

    out = tmp_path / "resumed"
    real_call = kitti._FrameWriter.__call__

    def interrupt_at_10(self, k):
        if k == 10:
            raise KeyboardInterrupt
        return real_call(self, k)

    monkeypatch.setattr(kitti._FrameWriter, "__call__", interrupt_at_10)
    with pytest.raises(KeyboardInterrupt):
        generate_kitti(out, seed=7, world=STATIC_WORLD, workers=1, **SMALL)
    stage = out.with_name("resumed.partial")
    assert not out.exists() and len(list((stage / ".resume" / "frames" / "00").glob("*.json"))) == 10

    rendered = _count_renders(monkeypatch, real_call)
    generate_kitti(out, seed=7, world=STATIC_WORLD, workers=1, **SMALL)
    assert rendered == list(range(10, SMALL["frames"]))   # only the frames without a marker
    assert not stage.exists() and not (out / ".resume").exists()
    files = _all_files(drive)
    assert files == _all_files(out)
    _, mismatch, errors = filecmp.cmpfiles(drive, out, [str(f) for f in files], shallow=False)
    assert not mismatch and not errors

    # another request does not reuse the markers of an interrupted one
    monkeypatch.setattr(kitti._FrameWriter, "__call__", interrupt_at_10)
    with pytest.raises(KeyboardInterrupt):
        generate_kitti(tmp_path / "other", seed=7, world=STATIC_WORLD, workers=1, **SMALL)
    rendered = _count_renders(monkeypatch, real_call)
    generate_kitti(tmp_path / "other", seed=8, world=STATIC_WORLD, workers=1, **SMALL)
    assert rendered == list(range(SMALL["frames"]))


def test_sigkill_with_frame_workers_then_resume_gives_the_bytes_of_an_uninterrupted_run(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    kw = dict(frames=160, image_size=(160, 48), lidar_beams=32, lidar_columns=512)
    out = tmp_path / "killed"
    code = (f"from admbench.synth import generate_kitti\n"
            f"generate_kitti({str(out)!r}, seed=3, workers=2, **{kw!r})\n")
    proc = subprocess.Popen([sys.executable, "-c", code], start_new_session=True)
    markers = out.with_name("killed.partial") / ".resume" / "frames" / "00"
    deadline = time.time() + 120
    while time.time() < deadline and len(list(markers.glob("*.json"))) < 40 and proc.poll() is None:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = len(list(markers.glob("*.json")))
    assert 40 <= done < kw["frames"], f"{done} frames finished before the kill"
    generate_kitti(out, seed=3, workers=1, **kw)
    clean = tmp_path / "clean"
    generate_kitti(clean, seed=3, workers=1, **kw)
    files = _all_files(clean)
    assert files == _all_files(out)
    _, mismatch, errors = filecmp.cmpfiles(clean, out, [str(f) for f in files], shallow=False)
    assert not mismatch and not errors


def test_a_pool_with_every_frame_marked_done_starts_no_worker_and_returns_the_recorded_results(tmp_path):
    from admbench.synth.parallel import FramePool

    markers = tmp_path / "markers"
    markers.mkdir()
    for k in range(5):
        (markers / f"{k}.json").write_text(str(10 * k))
    with FramePool(lambda job: pytest.fail("nothing to render"), None, 2, 5, markers) as pool:
        assert not pool._children
        assert pool.map() == [0, 10, 20, 30, 40]
