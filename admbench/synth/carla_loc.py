"""`admbench synth carla-loc`: synthetic towns written in the CARLA-Loc raw layout.

  OUT/<Town>/common_data.pkl                       imu / gt at 100 Hz, sensor timestamps (CARLA sim time)
  OUT/<Town>/lidar/<dyn>/<k>.pkl                   (N, 4) float32 x, y, z, intensity, CARLA left-handed, channel-major
  OUT/<Town>/seg_lidar/<dyn>/<k>.pkl               (N,) uint32 CARLA tags (pre-0.9.14 table)
  OUT/<Town>/radar/<dyn>/<k>.pkl                   (M, 4) float32 velocity, azimuth, altitude, depth [admbench addition]
  OUT/<Town>/<Weather>/<dyn>/stereo_{l,r}/<k>.png  8-bit BGR
  OUT/<Town>/sensor_config.yaml                    sensors, extrinsics, seeded degradations       [admbench addition]

Conventions: CARLA/UE is left-handed (x forward, y right, z up); the generator works right-handed
(x forward, y left, z up) and converts on write: points and accelerations (x, -y, z), gyro
(-x, y, -z), rotations [pitch, yaw, roll] in degrees with pitch and yaw negated.
Weather changes the cameras only (as CARLA renders it): LiDAR, segmentation and radar are one
recording per town and dynamics, shared by every weather.
"""

from __future__ import annotations

import pickle
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np
import yaml

from admbench.config.preprocess import DYNAMICS
from admbench.errors import InputError
from admbench.synth.camera import pixel_rays, render, to_bgr8
from admbench.synth.common import frame_markers, staged_output, stream, write_text
from admbench.synth.imu import ImuNoise, measure
from admbench.synth.lidar import LidarNoise, sweep, uniform_elevations
from admbench.synth.parallel import FramePool, WorkerProcesses, auto_workers
from admbench.synth.radar import RadarModel, detect
from admbench.synth.sensor_defaults import (
    CARLA_CAMERA_FOV,
    CARLA_CAMERA_SIZE,
    CARLA_LIDAR_CHANNELS,
    CARLA_LIDAR_LOWER_FOV,
    CARLA_LIDAR_POINTS_PER_SECOND,
    CARLA_LIDAR_UPPER_FOV,
    SHADOWS,
)
from admbench.synth.trajectory import MotionLimits, procedural_trajectory
from admbench.synth.weather import WEATHERS, degradation_parameters, degrade_image
from admbench.synth.world import World, WorldOptions

KIND = "synth-carla-loc"
"""Ownership marker kind of a `synth carla-loc` output folder (what its --overwrite may replace)."""
TICK = 0.01            # s, CARLA fixed_delta_seconds: IMU and GT every tick
SENSOR_EVERY = 10      # LiDAR, cameras and radar every 10 ticks (10 Hz)
FIRST_SENSOR_TICK = 10 # sensors start one period after the IMU, so frame 0 has IMU history
SIM_T0 = 1.0           # s, CARLA sim time of IMU sample 0
PICKLE_PROTOCOL = 4
FLIP = np.diag([1.0, -1.0, 1.0])


@dataclass(frozen=True)
class CarlaSensors:
    """Sensor blueprint attributes (CARLA names and units) and mountings in the vehicle frame (CARLA convention)."""

    lidar_channels: int = CARLA_LIDAR_CHANNELS
    lidar_upper_fov: float = CARLA_LIDAR_UPPER_FOV
    lidar_lower_fov: float = CARLA_LIDAR_LOWER_FOV
    lidar_points_per_second: int = CARLA_LIDAR_POINTS_PER_SECOND
    lidar_rotation_frequency: float = 10.0
    lidar_range: float = 100.0
    lidar_atmosphere_attenuation_rate: float = 0.004
    camera_width: int = CARLA_CAMERA_SIZE[0]
    camera_height: int = CARLA_CAMERA_SIZE[1]
    camera_fov: float = CARLA_CAMERA_FOV
    stereo_baseline: float = 0.5
    radar: RadarModel = field(default_factory=RadarModel)
    lidar_xyz: tuple[float, float, float] = (0.0, 0.0, 2.4)
    camera_xyz: tuple[float, float, float] = (1.5, 0.0, 1.6)   # left/right at y = -/+ baseline/2
    radar_xyz: tuple[float, float, float] = (2.3, 0.0, 1.0)
    vehicle_origin_height: float = 0.0                          # CARLA vehicle origin sits on the road


def _mount(xyz_carla) -> np.ndarray:
    """Sensor pose in the right-handed body frame from a CARLA (left-handed) mounting without rotation."""
    T = np.eye(4)
    T[:3, 3] = FLIP @ np.asarray(xyz_carla, dtype=np.float64)
    return T


def _dump(path: Path, obj) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        pickle.dump(obj, f, protocol=PICKLE_PROTOCOL)


def _validate(towns, weathers, dynamics, frames: int, sensors: CarlaSensors) -> None:
    if not towns:
        raise InputError("no town given")
    for t in towns:
        if not (t.startswith("Town") and t.replace("Town", "", 1).replace("HD", "").isdigit()):
            raise InputError(f"town name {t!r} is not like Town01 or Town10HD")
    for w in weathers:
        if w not in WEATHERS:
            raise InputError(f"unknown weather {w!r}; known: {', '.join(WEATHERS)}")
    for d in dynamics:
        if d not in DYNAMICS:
            raise InputError(f"unknown dynamics {d!r}; known: {', '.join(DYNAMICS)}")
    if not weathers or not dynamics:
        raise InputError("need at least one weather and one dynamics")
    if frames < 2:
        raise InputError(f"frames must be at least 2, got {frames}")
    if sensors.camera_width < 16 or sensors.camera_height < 16:
        raise InputError("camera must be at least 16x16 pixels")


def generate_carla_loc(out_dir, *, towns=("Town01",), frames: int = 300, weathers=WEATHERS, dynamics=DYNAMICS,
                       seed: int = 0, sensors: CarlaSensors | None = None, shadows: bool = SHADOWS,
                       imu_noise: ImuNoise | None = None, world: WorldOptions | None = None,
                       motion: MotionLimits | None = None, overwrite: bool = False,
                       progress: Callable[[str, int, int], None] | None = None, workers: int | None = None) -> dict:
    """Generate CARLA-Loc-layout towns; one ego drive per town shared by every weather and dynamics.

    ``workers`` processes render the frames (None: one per core for long drives); the output is
    byte-identical whatever their number.
    Returns a summary dict (paths, frames, sequences, timing).
    """
    sensors = sensors or CarlaSensors()
    imu_noise, world_opts, motion = imu_noise or ImuNoise(), world or WorldOptions(), motion or MotionLimits()
    towns, weathers, dynamics = tuple(towns), tuple(weathers), tuple(dynamics)
    _validate(towns, weathers, dynamics, int(frames), sensors)
    auto_workers(int(frames), workers)   # a bad count fails before anything is written
    started = time.perf_counter()
    summary = {"layout": "carla-loc", "root": str(Path(out_dir)), "seed": int(seed), "sequences": {}}
    request = {"generator": "admbench synth carla-loc", "towns": list(towns), "frames": int(frames),
               "weathers": list(weathers), "dynamics": list(dynamics), "seed": int(seed), "shadows": bool(shadows),
               "sensors": asdict(sensors), "imu_noise": asdict(imu_noise), "world": asdict(world_opts),
               "motion": asdict(motion)}
    with staged_output(Path(out_dir), overwrite, request, kind=KIND) as root, \
            WorkerProcesses(auto_workers(int(frames), workers)) as processes:
        for town in towns:
            info = _town(root / town, town, int(frames), weathers, dynamics, int(seed), sensors, shadows,
                         imu_noise, world_opts, motion, progress, workers, frame_markers(root, town), processes)
            for w in weathers:
                for d in dynamics:
                    summary["sequences"][f"{town}/{w}/{d}"] = info
    elapsed = time.perf_counter() - started
    total = int(frames) * len(towns)
    summary.update(seconds=elapsed, frames=total, frames_per_second=total / elapsed if elapsed > 0 else float("inf"))
    return summary


def carla_rotation_deg(rpy: np.ndarray) -> np.ndarray:
    """Right-handed (roll, pitch, yaw) rad -> carla.Rotation [pitch, yaw, roll] deg (pitch, yaw negated)."""
    return np.rad2deg(np.stack([-rpy[:, 1], -rpy[:, 2], rpy[:, 0]], axis=1))


@dataclass(frozen=True)
class _TownJob:
    """Everything a process needs to rebuild a town's drive and world and write any of its frames (picklable)."""

    tdir: Path
    town: str
    n: int
    weathers: tuple
    dynamics: tuple
    seed: int
    sensors: CarlaSensors
    shadows: bool
    world_opts: WorldOptions
    motion: MotionLimits


def _town_scene(job: _TownJob):
    """The seeded ego drive and world of a town: rebuilt identically in every process."""
    traj = procedural_trajectory((job.n - 1) * SENSOR_EVERY * TICK, stream(job.seed, "carla-trajectory", job.town),
                                 job.motion)
    world = World(traj, stream(job.seed, "carla-world", job.town), job.sensors.vehicle_origin_height, job.world_opts)
    degr = {w: degradation_parameters(w, stream(job.seed, "carla-weather", job.town, w)) for w in job.weathers}
    return traj, world, degr


def _town(tdir: Path, town: str, n: int, weathers, dynamics, seed: int, sensors: CarlaSensors, shadows: bool,
          imu_noise: ImuNoise, world_opts: WorldOptions, motion: MotionLimits, progress, workers: int | None,
          markers: Path, processes: WorkerProcesses) -> dict:
    job = _TownJob(tdir, town, n, tuple(weathers), tuple(dynamics), seed, sensors, shadows, world_opts, motion)
    # Frame workers start first: they import and build the scene while this process writes the tables.
    with FramePool(_TownFrameWriter, job, auto_workers(n, workers), n, markers, processes) as pool:
        traj, world, degr = _town_scene(job)
        _town_tables(job, traj, degr, imu_noise)
        counts = pool.map(None if progress is None else (lambda done: progress(town, done, n)))
    return {"frames": n, "town": town, "mean_points_per_scan": round(float(np.mean(np.concatenate(counts))), 1),
            "path_length_m": round(float(world.path.length), 3)}


def _frame_times(n: int):
    """Sim time and trajectory time of every tick, and the ticks of the n sensor frames."""
    # Clock: sim time s = SIM_T0 + tick * TICK; trajectory time tau = 0 at sensor frame 0.
    ticks = np.arange(FIRST_SENSOR_TICK + (n - 1) * SENSOR_EVERY + 1)
    sim = SIM_T0 + ticks * TICK
    tau = (ticks - FIRST_SENSOR_TICK) * TICK
    return sim, tau, FIRST_SENSOR_TICK + np.arange(n) * SENSOR_EVERY


def _town_tables(job: _TownJob, traj, degr: dict, imu_noise: ImuNoise) -> None:
    """common_data.pkl (100 Hz IMU and GT, sensor timestamps) and sensor_config.yaml of one town."""
    sim, tau, frame_ticks = _frame_times(job.n)
    t_sensor = sim[frame_ticks]
    imu = measure(traj, tau, stream(job.seed, "carla-imu", job.town), imu_noise)
    acc = imu.acc @ FLIP              # (x, -y, z)
    gyro = -(imu.gyro @ FLIP)         # (-x, y, -z)
    loc = traj.pos(tau) @ FLIP
    # CARLA's IMU warm-up: sample 0 reads pure gravity, sample 1 a finite-difference spike from the origin.
    acc[0], gyro[0] = [0.0, 0.0, 9.81], 0.0
    acc[1] = acc[1] + loc[1] / TICK ** 2
    common = {
        "imu": {"acc": acc, "gyro": gyro, "timestamp": sim.copy()},
        "gt": {"timestamp": sim.copy(), "location": loc, "rotation": carla_rotation_deg(traj.rpy(tau))},
        "lidar": {"timestamp": t_sensor.copy()}, "cam_left": {"timestamp": t_sensor.copy()},
        "cam_right": {"timestamp": t_sensor.copy()}, "radar": {"timestamp": t_sensor.copy()},
    }
    _dump(job.tdir / "common_data.pkl", common)
    cfg = _sensor_config(job.town, job.seed, job.n, job.sensors, imu_noise, degr)
    write_text(job.tdir / "sensor_config.yaml", yaml.safe_dump(cfg, sort_keys=True))


class _TownFrameWriter:
    """Renders sensor frame k of a town (LiDAR, segmentation, radar, stereo per weather) for every dynamics."""

    def __init__(self, job: _TownJob):
        self.job = job
        sensors = job.sensors
        self.traj, self.world, self.degr = _town_scene(job)
        _, tau, frame_ticks = _frame_times(job.n)
        self.tau_frames = tau[frame_ticks]
        W, H = sensors.camera_width, sensors.camera_height
        f = W / (2 * np.tan(np.deg2rad(sensors.camera_fov) / 2))
        self.K = np.array([[f, 0, W / 2], [0, f, H / 2], [0, 0, 1.0]])
        self.rays = pixel_rays(self.K, W, H)
        # OpenCV camera axes (x right, y down, z forward) in the right-handed body frame (x fwd, y left, z up).
        R_body_cv = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        self.cams = {}
        for name, side in (("stereo_l", -0.5), ("stereo_r", 0.5)):
            x, y, z = sensors.camera_xyz
            T = _mount((x, y + side * sensors.stereo_baseline, z))
            T[:3, :3] = R_body_cv
            self.cams[name] = T
        self.T_lidar, self.T_radar = _mount(sensors.lidar_xyz), _mount(sensors.radar_xyz)
        per_channel = int(round(sensors.lidar_points_per_second
                                / (sensors.lidar_channels * sensors.lidar_rotation_frequency)))
        # increasing, clockwise from above
        self.az_ue = -np.pi + 2 * np.pi * (np.arange(per_channel) + 0.5) / per_channel
        self.elev = uniform_elevations(sensors.lidar_channels, sensors.lidar_upper_fov, sensors.lidar_lower_fov)
        self.lidar_noise = LidarNoise(range_sigma=0.0, intensity_sigma=0.0, min_range=0.0,
                                      max_range=sensors.lidar_range, dropout=0.0)
        sun_rng = stream(job.seed, "carla-sun", job.town)
        sun_az, sun_el = sun_rng.uniform(-np.pi, np.pi), sun_rng.uniform(np.deg2rad(30), np.deg2rad(65))
        self.sun = np.array([np.cos(sun_el) * np.cos(sun_az), np.cos(sun_el) * np.sin(sun_az), np.sin(sun_el)])

    def __call__(self, k: int) -> list[int]:
        job, sensors, traj, degr = self.job, self.job.sensors, self.traj, self.degr
        seed, town, tdir = job.seed, job.town, job.tdir
        W, H = sensors.camera_width, sensors.camera_height
        tk = float(self.tau_frames[k])
        counts = []
        for dyn in job.dynamics:
            frame_scene = self.world.scene_at(tk) if dyn == "dynamic" else self.world.static_scene
            times = np.full(len(self.az_ue), tk)   # CARLA LiDAR: one physics snapshot per measurement
            sw = sweep(frame_scene, traj, self.T_lidar, self.elev, -self.az_ue, times, tk, self.lidar_noise,
                       stream(seed, "carla-lidar", town, dyn, k))
            r = np.where(sw.valid, sw.range, 0.0)
            inten = np.exp(-sensors.lidar_atmosphere_attenuation_rate * r)
            tags = np.zeros(len(sw.range), dtype=np.uint32)
            tags[sw.hits.index] = sw.hits.tag
            v = sw.valid
            _dump(tdir / "lidar" / dyn / f"{k}.pkl", _lidar_array(sw.dirs_sensor[v], r[v], inten[v]))
            _dump(tdir / "seg_lidar" / dyn / f"{k}.pkl", tags[v])
            counts.append(int(v.sum()))
            det = detect(frame_scene, traj, self.T_radar, tk, sensors.radar, stream(seed, "carla-radar", town, dyn, k))
            radar = np.stack([det.velocity, -det.azimuth, det.altitude, det.depth], axis=1).astype(np.float32)
            _dump(tdir / "radar" / dyn / f"{k}.pkl", radar)
            for cam, T_bc in self.cams.items():
                T_wc = traj.pose(np.array([tk]))[0] @ T_bc
                img = render(frame_scene, T_wc, self.K, W, H, self.sun, rays_cam=self.rays, shadows=job.shadows)
                for w in job.weathers:
                    rgb = degrade_image(img.rgb, img.depth, self.rays, degr[w],
                                        stream(seed, "carla-image", town, w, dyn, cam, k))
                    out = tdir / w / dyn / cam / f"{k}.png"
                    out.parent.mkdir(parents=True, exist_ok=True)
                    if not cv2.imwrite(str(out), to_bgr8(rgb)):
                        raise RuntimeError(f"could not write {out}")
        return counts


def _lidar_array(dirs_sensor: np.ndarray, r: np.ndarray, intensity: np.ndarray) -> np.ndarray:
    """(N, 4) float32 x, y, z, intensity in CARLA's left-handed sensor frame."""
    xyz = (dirs_sensor * r[:, None]) * np.diag(FLIP)   # flip y (elementwise: no BLAS)
    return np.hstack([xyz, intensity[:, None]]).astype(np.float32)


def _sensor_config(town: str, seed: int, frames: int, s: CarlaSensors, imu_noise: ImuNoise, degr: dict) -> dict:
    xyz = lambda p: {"x": float(p[0]), "y": float(p[1]), "z": float(p[2]), "roll": 0.0, "pitch": 0.0, "yaw": 0.0}  # noqa: E731
    cx, cy, cz = s.camera_xyz
    return {
        "generator": "admbench synth carla-loc", "town": town, "seed": seed, "frames": frames,
        "coordinate_frame": "CARLA/UE left-handed: x forward, y right, z up; rotations carla.Rotation degrees",
        "clock": {"imu_rate_hz": 1 / TICK, "gt_rate_hz": 1 / TICK, "sensor_rate_hz": 1 / (TICK * SENSOR_EVERY),
                  "sim_time_of_imu_sample_0_s": SIM_T0, "first_sensor_tick": FIRST_SENSOR_TICK,
                  "imu_warmup_samples": [0, 1]},
        "lidar": {"channels": s.lidar_channels, "upper_fov": s.lidar_upper_fov, "lower_fov": s.lidar_lower_fov,
                  "points_per_second": s.lidar_points_per_second, "rotation_frequency": s.lidar_rotation_frequency,
                  "range": s.lidar_range, "atmosphere_attenuation_rate": s.lidar_atmosphere_attenuation_rate,
                  "horizontal_fov": 360.0, "point_order": "channel-major, channel 0 = highest beam",
                  "intensity": "exp(-atmosphere_attenuation_rate * distance)"},
        "camera": {"width": s.camera_width, "height": s.camera_height, "fov": s.camera_fov,
                   "baseline": s.stereo_baseline, "format": "PNG 8-bit BGR"},
        "radar": {"horizontal_fov": s.radar.horizontal_fov, "vertical_fov": s.radar.vertical_fov,
                  "range": s.radar.range, "points_per_second": s.radar.points_per_second,
                  "columns": ["velocity", "azimuth", "altitude", "depth"],
                  "convention": "velocity m/s positive receding; azimuth rad positive to the right; "
                                "altitude rad; depth m"},
        "imu": {"noise": imu_noise.as_dict(), "frame": "vehicle (= ground-truth body)"},
        "extrinsics": {"imu": xyz((0.0, 0.0, 0.0)), "lidar": xyz(s.lidar_xyz), "radar": xyz(s.radar_xyz),
                       "cam_left": xyz((cx, cy - s.stereo_baseline / 2, cz)),
                       "cam_right": xyz((cx, cy + s.stereo_baseline / 2, cz)),
                       "vehicle_origin_height_above_road": s.vehicle_origin_height},
        "ground_truth": "common_data.pkl gt: vehicle (= IMU) pose, location m in the UE world, "
                        "rotation [pitch, yaw, roll] deg",
        "degradations": degr,
    }
