"""`admbench synth kitti`: a synthetic drive written as the KITTI odometry tree and the matching raw drives.

Layout (both read unchanged by pykitti.odometry / pykitti.raw):
  OUT/odometry/dataset/sequences/NN/{velodyne/%06d.bin, image_2/%06d.png, calib.txt, times.txt}
  OUT/odometry/dataset/poses/NN.txt            T_cam0(0)_cam0(k), rectified cam0 frame
  OUT/odometry/mapping.txt                     odometry -> raw table, devkit readme format
  OUT/raw/DATE/calib_{cam_to_cam,velo_to_cam,imu_to_velo}.txt
  OUT/raw/DATE/DATE_drive_XXXX_sync/{image_02,velodyne_points,oxts}/...   10 Hz, scans not compensated
  OUT/raw/DATE/DATE_drive_XXXX_extract/oxts/...                          100 Hz, all 30 fields
  OUT/synth.yaml                               generator options and seed (admbench addition)
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from datetime import datetime, timedelta
from pathlib import Path

import cv2
import numpy as np
import yaml

from admbench.errors import InputError
from admbench.synth.camera import pixel_rays, render, to_bgr8
from admbench.synth.common import file_crc32, frame_markers, staged_output, stream, write_text
from admbench.synth.imu import ImuNoise, measure
from admbench.synth.kitti_calib import KITTI_IMAGE_SIZE, VELO_HEIGHT, KittiCalib, build_calib
from admbench.synth.lidar import LidarNoise, hdl64e_elevations, spinning_columns, sweep
from admbench.synth.oxts import DATAFORMAT, format_packet, oxts_packets
from admbench.synth.parallel import FramePool, WorkerProcesses, auto_workers
from admbench.synth.sensor_defaults import (
    HDL64E_COLUMNS,
    KITTI_FRAME_PERIOD,
    KITTI_LIDAR_BEAMS,
    KITTI_RAW_DATE,
    SHADOWS,
)
from admbench.synth.trajectory import (
    MotionLimits,
    Trajectory,
    procedural_trajectory,
    read_kitti_poses,
    trajectory_from_poses,
)
from admbench.synth.world import World, WorldOptions

KIND = "synth-kitti"
"""Ownership marker kind of a `synth kitti` output folder (what its --overwrite may replace)."""
OXTS_RATE = 100.0


@dataclass(frozen=True)
class KittiSynthOptions:
    frames: int = 300
    seed: int = 0
    image_size: tuple[int, int] = KITTI_IMAGE_SIZE
    lidar_beams: int = 64
    lidar_columns: int = HDL64E_COLUMNS
    frame_period: float = KITTI_FRAME_PERIOD
    date: str = "2011_10_03"
    first_drive: int = 1
    shadows: bool = True
    imu_noise: ImuNoise = field(default_factory=ImuNoise)
    lidar_noise: LidarNoise = field(default_factory=LidarNoise)
    world: WorldOptions = field(default_factory=WorldOptions)
    motion: MotionLimits = field(default_factory=MotionLimits)


def kitti_timestamp(seconds_of_day: float, date: str) -> str:
    """KITTI raw timestamp text 'YYYY-MM-DD HH:MM:SS.fffffffff' (ns), from seconds after midnight."""
    ns = int(round(seconds_of_day * 1e9))
    day = datetime.strptime(date, "%Y_%m_%d")
    whole = day + timedelta(seconds=ns // 1_000_000_000)
    return f"{whole:%Y-%m-%d %H:%M:%S}.{ns % 1_000_000_000:09d}"


def _validate(sequences, opts: KittiSynthOptions, trajectory) -> None:
    if not sequences:
        raise InputError("no sequence ids given")
    for s in sequences:
        if not (len(s) == 2 and s.isdigit()):
            raise InputError(f"sequence id {s!r} is not two digits like '00'")
    if len(set(sequences)) != len(sequences):
        raise InputError("sequence ids repeat")
    if opts.frames < 2:
        raise InputError(f"frames must be at least 2, got {opts.frames}")
    w, h = opts.image_size
    if w < 16 or h < 16:
        raise InputError(f"image size {w}x{h} too small (at least 16x16)")
    if opts.lidar_beams < 2 or opts.lidar_columns < 16:
        raise InputError("LiDAR needs at least 2 beams and 16 columns")
    try:
        datetime.strptime(opts.date, "%Y_%m_%d")
    except ValueError:
        raise InputError(f"date {opts.date!r} is not YYYY_MM_DD") from None


def _trajectory(opts: KittiSynthOptions, seq: str, calib: KittiCalib, trajectory) -> tuple[Trajectory, int]:
    if trajectory is None:
        duration = (opts.frames - 1) * opts.frame_period
        return procedural_trajectory(duration, stream(opts.seed, "trajectory", seq), opts.motion), opts.frames
    poses = read_kitti_poses(Path(trajectory))
    if opts.frames > len(poses):
        raise InputError(f"asked for {opts.frames} frames but the pose file has {len(poses)}", path=trajectory)
    return trajectory_from_poses(poses[:opts.frames], opts.frame_period, calib.T_cam0_imu), opts.frames


def generate_kitti(out_dir, *, sequences=("00",), frames: int = 300, seed: int = 0,
                   image_size: tuple[int, int] = KITTI_IMAGE_SIZE, lidar_beams: int = KITTI_LIDAR_BEAMS,
                   lidar_columns: int = HDL64E_COLUMNS, trajectory=None, frame_period: float = KITTI_FRAME_PERIOD,
                   date: str = KITTI_RAW_DATE, first_drive: int = 1, shadows: bool = SHADOWS, overwrite: bool = False,
                   progress: Callable[[str, int, int], None] | None = None, workers: int | None = None,
                   **extra) -> dict:
    """Generate synthetic KITTI odometry sequences and their raw drives under ``out_dir``.

    ``trajectory`` is None (seeded procedural drive) or a KITTI poses file to follow (e.g. a real
    ground truth). ``extra`` may hold imu_noise / lidar_noise / world / motion option objects.
    ``workers`` processes render the frames (None: one per core for long sequences); the output
    is byte-identical whatever their number.
    Returns a summary dict (paths, frames, drive names, timing).
    """
    opts = KittiSynthOptions(frames=int(frames), seed=int(seed), image_size=tuple(int(v) for v in image_size),
                             lidar_beams=int(lidar_beams), lidar_columns=int(lidar_columns),
                             frame_period=float(frame_period), date=date, first_drive=int(first_drive),
                             shadows=bool(shadows), **extra)
    sequences = tuple(str(s) for s in sequences)
    _validate(sequences, opts, trajectory)
    auto_workers(opts.frames, workers)   # a bad count fails before anything is written
    calib = build_calib(opts.image_size)
    started = time.perf_counter()
    summary = {"layout": "kitti", "root": str(Path(out_dir)), "seed": opts.seed, "sequences": {}}
    request = {"generator": "admbench synth kitti", "options": _plain(asdict(opts)), "sequences": list(sequences),
               "trajectory": None if trajectory is None else file_crc32(trajectory)}
    with staged_output(Path(out_dir), overwrite, request, kind=KIND, inputs=[trajectory]) as root:
        odo = root / "odometry" / "dataset"
        raw = root / "raw" / opts.date
        write_text(raw / "calib_cam_to_cam.txt", calib.cam_to_cam)
        write_text(raw / "calib_velo_to_cam.txt", calib.velo_to_cam)
        write_text(raw / "calib_imu_to_velo.txt", calib.imu_to_velo)
        mapping = ["Nr.     Sequence name     Start   End"]
        with WorkerProcesses(auto_workers(opts.frames, workers)) as processes:
            for i, seq in enumerate(sequences):
                drive = f"{opts.first_drive + i:04d}"
                info = _sequence(odo, raw, seq, drive, i, opts, calib, trajectory, progress, workers,
                                 frame_markers(root, seq), processes)
                mapping.append(f"{seq}: {opts.date}_drive_{drive} {0:06d} {info['frames'] - 1:06d}")
                summary["sequences"][seq] = info
        write_text(root / "odometry" / "mapping.txt", "\n".join(mapping) + "\n")
        manifest = {"generator": "admbench synth kitti", "options": _plain(asdict(opts)),
                    "trajectory": str(trajectory) if trajectory is not None else "procedural",
                    "sequences": summary["sequences"]}
        write_text(root / "synth.yaml", yaml.safe_dump(manifest, sort_keys=True))
    elapsed = time.perf_counter() - started
    total = sum(s["frames"] for s in summary["sequences"].values())
    summary.update(seconds=elapsed, frames=total, frames_per_second=total / elapsed if elapsed > 0 else float("inf"))
    return summary


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return obj


def scene(opts: KittiSynthOptions, seq: str, calib: KittiCalib, trajectory=None) -> tuple[Trajectory, World, int]:
    """The trajectory and world of one sequence, exactly as the generator builds them (for checks)."""
    traj, n = _trajectory(opts, seq, calib, trajectory)
    body_height = VELO_HEIGHT + calib.T_velo_imu[2, 3]   # IMU height above the road
    return traj, World(traj, stream(opts.seed, "world", seq), body_height, opts.world), n


@dataclass(frozen=True)
class _FrameJob:
    """Everything a process needs to render and write any frame of one sequence (picklable)."""

    opts: KittiSynthOptions
    seq: str
    calib: KittiCalib
    trajectory: object
    seq_dir: Path
    sync: Path


class _FrameWriter:
    """Renders frame k of a sequence (LiDAR sweep + camera image) and writes its four files."""

    def __init__(self, job: _FrameJob):
        opts, calib = job.opts, job.calib
        self.job = job
        self.traj, self.world, n = scene(opts, job.seq, calib, job.trajectory)
        self.T_w_cam0 = self.traj.pose(np.arange(n) * opts.frame_period) @ np.linalg.inv(calib.T_cam0_imu)
        self.K2 = calib.P[2][:, :3]
        self.rays = pixel_rays(self.K2, *opts.image_size).astype(np.float32)
        self.elev = hdl64e_elevations(opts.lidar_beams)
        sun_rng = stream(opts.seed, "sun", job.seq)
        sun_az, sun_el = sun_rng.uniform(-np.pi, np.pi), sun_rng.uniform(np.deg2rad(25), np.deg2rad(60))
        self.sun = np.array([np.cos(sun_el) * np.cos(sun_az), np.cos(sun_el) * np.sin(sun_az), np.sin(sun_el)])

    def __call__(self, k: int) -> int:
        job, opts, calib = self.job, self.job.opts, self.job.calib
        tk = k * opts.frame_period
        frame_scene = self.world.scene_at(tk)
        az, col_t = spinning_columns(opts.lidar_columns, tk, opts.frame_period)
        sw = sweep(frame_scene, self.traj, calib.T_imu_velo, self.elev, az, col_t, tk, opts.lidar_noise,
                   stream(opts.seed, "lidar", job.seq, k))
        v = sw.valid
        inten = sw.intensity[v, None]
        np.hstack([sw.points_ref[v], inten]).astype("<f4").tofile(job.seq_dir / "velodyne" / f"{k:06d}.bin")
        np.hstack([sw.points_raw[v], inten]).astype("<f4").tofile(job.sync / "velodyne_points" / "data"
                                                                  / f"{k:010d}.bin")
        T_w_cam2 = self.T_w_cam0[k].copy()
        T_w_cam2[:3, 3] = self.T_w_cam0[k, :3, :3] @ calib.cam_offset(2) + self.T_w_cam0[k, :3, 3]
        w, h = opts.image_size
        img = render(frame_scene, T_w_cam2, self.K2, w, h, self.sun, rays_cam=self.rays, shadows=opts.shadows)
        ok, png = cv2.imencode(".png", to_bgr8(img.rgb))
        if not ok:
            raise RuntimeError(f"PNG encoding failed for frame {k}")
        (job.seq_dir / "image_2" / f"{k:06d}.png").write_bytes(png.tobytes())
        (job.sync / "image_02" / "data" / f"{k:010d}.png").write_bytes(png.tobytes())
        return int(v.sum())


def _sequence(odo: Path, raw: Path, seq: str, drive: str, index: int, opts: KittiSynthOptions, calib: KittiCalib,
              trajectory, progress, workers: int | None, markers: Path, processes: WorkerProcesses) -> dict:
    traj, n = _trajectory(opts, seq, calib, trajectory)
    seq_dir = odo / "sequences" / seq
    sync = raw / f"{opts.date}_drive_{drive}_sync"
    extract = raw / f"{opts.date}_drive_{drive}_extract"
    for d in (seq_dir / "velodyne", seq_dir / "image_2", sync / "image_02" / "data",
              sync / "velodyne_points" / "data", sync / "oxts" / "data", extract / "oxts" / "data", odo / "poses"):
        d.mkdir(parents=True, exist_ok=True)
    # Frame workers start first: they import and build the scene while this process writes the rest.
    job = _FrameJob(opts, seq, calib, trajectory, seq_dir, sync)
    with FramePool(_FrameWriter, job, auto_workers(n, workers), n, markers, processes) as pool:
        info = _sequence_tables(odo, seq_dir, sync, extract, seq, index, opts, calib, traj, n)
        counts = pool.map(None if progress is None else (lambda done: progress(seq, done, n)))
    return {**info, "frames": n, "drive": f"{opts.date}_drive_{drive}", "raw_start": 0, "raw_end": n - 1,
            "mean_points_per_scan": round(float(np.mean(counts)), 1)}


def _sequence_tables(odo: Path, seq_dir: Path, sync: Path, extract: Path, seq: str, index: int,
                     opts: KittiSynthOptions, calib: KittiCalib, traj: Trajectory, n: int) -> dict:
    """Calibration, timestamps, OXTS packets and ground-truth poses of one sequence."""
    period = opts.frame_period
    t_frames = np.arange(n) * period
    clock0 = 12 * 3600.0 + 600.0 * index + 0.25       # seconds after midnight of frame 0 (no wall clock)

    # IMU / OXTS at 100 Hz on its own clock phase, covering every sweep.
    phase = stream(opts.seed, "oxts-phase", seq).uniform(0.0, 1.0 / OXTS_RATE)
    t_lo, t_hi = -period / 2 - 0.05, t_frames[-1] + period / 2 + 0.05
    t_oxts = np.arange(np.ceil((t_lo - phase) * OXTS_RATE),
                       np.floor((t_hi - phase) * OXTS_RATE) + 1) / OXTS_RATE + phase
    imu = measure(traj, t_oxts, stream(opts.seed, "imu", seq), opts.imu_noise)
    packets = oxts_packets(traj, imu, stream(opts.seed, "oxts", seq), origin=traj.pos(np.array([0.0]))[0])
    nearest = np.clip(np.searchsorted(t_oxts, t_frames), 1, len(t_oxts) - 1)
    nearest -= (t_frames - t_oxts[nearest - 1]) < (t_oxts[nearest] - t_frames)

    write_text(seq_dir / "calib.txt", calib.odometry)
    write_text(seq_dir / "times.txt", "".join(f"{t:e}\n" for t in t_frames - t_frames[0]))
    ts = lambda arr: "".join(kitti_timestamp(clock0 + t, opts.date) + "\n" for t in arr)  # noqa: E731
    write_text(sync / "velodyne_points" / "timestamps.txt", ts(t_frames))
    write_text(sync / "velodyne_points" / "timestamps_start.txt", ts(t_frames - period / 2))
    write_text(sync / "velodyne_points" / "timestamps_end.txt", ts(t_frames + period / 2))
    write_text(sync / "image_02" / "timestamps.txt", ts(t_frames))
    write_text(sync / "oxts" / "timestamps.txt", ts(t_oxts[nearest]))
    write_text(sync / "oxts" / "dataformat.txt", DATAFORMAT)
    write_text(extract / "oxts" / "timestamps.txt", ts(t_oxts))
    write_text(extract / "oxts" / "dataformat.txt", DATAFORMAT)
    lines = [format_packet(p) for p in packets]
    for j, line in enumerate(lines):
        (extract / "oxts" / "data" / f"{j:010d}.txt").write_text(line)
    for k, j in enumerate(nearest):
        (sync / "oxts" / "data" / f"{k:010d}.txt").write_text(lines[j])

    # Ground truth: rectified cam0 poses relative to frame 0.
    T_cam0_imu = calib.T_cam0_imu
    T_w_cam0 = traj.pose(t_frames) @ np.linalg.inv(T_cam0_imu)  # general inverse: calib rotations are rounded
    poses = np.linalg.inv(T_w_cam0[0]) @ T_w_cam0
    write_text(odo / "poses" / f"{seq}.txt", "".join(" ".join(f"{v:.9e}" for v in p[:3].ravel()) + "\n" for p in poses))

    path = np.sum(np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1))
    return {"oxts_samples": len(t_oxts), "path_length_m": round(float(path), 3)}
