"""Smooth ego trajectories with analytic derivatives, so every sensor sees one consistent motion.

World frame: right-handed, x east, y north, z up (the OXTS / pykitti world). Body frame: the IMU,
x forward, y left, z up. Orientation is the OXTS Euler triple (roll, pitch, yaw) with
R = Rz(yaw) Ry(pitch) Rx(roll); positive pitch = front down, as in the OXTS data format.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.interpolate import BSpline, PchipInterpolator, make_interp_spline, make_smoothing_spline

from admbench.errors import InputError
from admbench.geometry.se3 import euler_to_matrix, invert, make_pose, matrix_to_euler

GRAVITY = 9.81
"""m/s^2, along -z of the world frame."""


@dataclass(frozen=True)
class Trajectory:
    """Position and Euler splines of the body in the world over [t_min, t_max] seconds."""

    position: BSpline
    euler: BSpline
    t_min: float
    t_max: float

    def _check(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=np.float64)
        if t.size and (t.min() < self.t_min - 1e-9 or t.max() > self.t_max + 1e-9):
            raise ValueError(f"times {t.min():.3f}..{t.max():.3f} s outside the trajectory "
                             f"{self.t_min:.3f}..{self.t_max:.3f} s")
        return t

    def pos(self, t, nu: int = 0) -> np.ndarray:
        """Position (nu=0), velocity (1) or acceleration (2) in the world, shape (..., 3)."""
        return self.position(self._check(t), nu)

    def rpy(self, t, nu: int = 0) -> np.ndarray:
        """Euler angles (roll, pitch, yaw) in rad, or their time derivatives, shape (..., 3)."""
        return self.euler(self._check(t), nu)

    def rotation(self, t) -> np.ndarray:
        return euler_to_matrix(self.rpy(t))

    def pose(self, t) -> np.ndarray:
        """T_world_body (..., 4, 4)."""
        return make_pose(self.rotation(t), self.pos(t))

    def angular_velocity_body(self, t) -> np.ndarray:
        """Body angular rate (rad/s) from the Euler rates of R = Rz Ry Rx."""
        (phi, theta, _), (dphi, dtheta, dpsi) = np.moveaxis(self.rpy(t), -1, 0), np.moveaxis(self.rpy(t, 1), -1, 0)
        wx = dphi - dpsi * np.sin(theta)
        wy = dtheta * np.cos(phi) + dpsi * np.cos(theta) * np.sin(phi)
        wz = -dtheta * np.sin(phi) + dpsi * np.cos(theta) * np.cos(phi)
        return np.stack([wx, wy, wz], axis=-1)

    def specific_force_body(self, t) -> np.ndarray:
        """What an ideal accelerometer reads: R^T (a + g e_z); +9.81 on z when level and at rest."""
        acc = self.pos(t, 2) + np.array([0.0, 0.0, GRAVITY])
        return np.einsum("...ji,...j->...i", self.rotation(t), acc)

    def velocity_body(self, t) -> np.ndarray:
        return np.einsum("...ji,...j->...i", self.rotation(t), self.pos(t, 1))


@dataclass(frozen=True)
class MotionLimits:
    """Plausible passenger-car dynamics for the procedural trajectory."""

    max_speed: float = 15.0          # m/s
    max_lateral_acc: float = 3.0     # m/s^2, comfortable cornering
    max_grade: float = 0.06          # road slope (rise over run)
    min_radius: float = 12.0         # m, tightest turn
    roll_per_lat_acc: float = 0.006  # rad of body roll per m/s^2 of lateral acceleration
    stop_probability: float = 0.15   # chance that a speed knot is a stop


def _knots(rng: np.random.Generator, t0: float, t1: float, spacing: float) -> np.ndarray:
    return np.arange(t0 - spacing, t1 + 2 * spacing, spacing)


def procedural_trajectory(duration: float, rng: np.random.Generator, limits: MotionLimits = MotionLimits(),
                          margin: float = 2.0, dt: float = 0.01) -> Trajectory:
    """A seeded drive over [-margin, duration + margin]: speed 0..max, turns, slopes, body roll.

    Speed and curvature are random smooth profiles (monotone cubic through random knots, so no
    overshoot beyond the limits); heading is the integral of speed x curvature, and the path is
    integrated without side slip, as a car rolls.
    """
    t = np.arange(-margin, duration + margin + dt / 2, dt)
    tk = _knots(rng, t[0], t[-1], 4.0)
    speed_k = rng.uniform(3.0, limits.max_speed, tk.size)
    speed_k[rng.random(tk.size) < limits.stop_probability] = 0.0
    speed_k[:2] = rng.uniform(4.0, 10.0)  # start moving, so frame 0 is not degenerate
    speed = np.clip(PchipInterpolator(tk, speed_k)(t), 0.0, limits.max_speed)

    tc = _knots(rng, t[0], t[-1], 6.0)
    curv_k = rng.uniform(-1.0, 1.0, tc.size) / limits.min_radius
    curv_k[rng.random(tc.size) < 0.35] = 0.0  # straights
    curv = PchipInterpolator(tc, curv_k)(t)
    # Lateral acceleration v^2 k limited: tight turns only when slow.
    curv = np.clip(curv, -limits.max_lateral_acc / np.maximum(speed, 1.0) ** 2,
                   limits.max_lateral_acc / np.maximum(speed, 1.0) ** 2)
    yaw_rate = speed * curv
    yaw = rng.uniform(-np.pi, np.pi) + cumulative_trapezoid(yaw_rate, t, initial=0.0)

    tg = _knots(rng, t[0], t[-1], 8.0)
    grade = PchipInterpolator(tg, rng.uniform(-limits.max_grade, limits.max_grade, tg.size))(t)
    pitch = -np.arctan(grade)  # uphill = nose up = negative OXTS pitch
    roll = limits.roll_per_lat_acc * speed * yaw_rate  # leans out of the turn: left turn -> left side up

    fwd = np.stack([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), -np.sin(pitch)], axis=1)
    pos = cumulative_trapezoid(speed[:, None] * fwd, t, axis=0, initial=0.0)
    pos = pos - pos[np.searchsorted(t, 0.0)]
    return _fit(t, pos, np.stack([roll, pitch, yaw], axis=1), step=5)


def _fit(t: np.ndarray, pos: np.ndarray, rpy: np.ndarray, step: int) -> Trajectory:
    """Quintic interpolation through every ``step``-th sample: C4-smooth, so IMU values are well defined."""
    sel = np.arange(0, t.size, step)
    if sel[-1] != t.size - 1:
        sel = np.append(sel, t.size - 1)
    return Trajectory(make_interp_spline(t[sel], pos[sel], k=5), make_interp_spline(t[sel], rpy[sel], k=5),
                      float(t[0]), float(t[-1]))


def read_kitti_poses(path: Path) -> np.ndarray:
    """KITTI poses file (N lines of 12 floats) -> (N, 4, 4), with clear errors for bad lines."""
    path = Path(path)
    if not path.is_file():
        raise InputError("pose file not found", path=path)
    poses = []
    for i, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        parts = line.split()
        if len(parts) != 12:
            raise InputError(f"expected 12 numbers, found {len(parts)}", path=path, line=i)
        try:
            values = np.array([float(p) for p in parts])
        except ValueError as exc:
            raise InputError(f"not a number ({exc})", path=path, line=i) from None
        poses.append(np.vstack([values.reshape(3, 4), [0, 0, 0, 1]]))
    if len(poses) < 4:
        raise InputError(f"need at least 4 poses, found {len(poses)}", path=path)
    return np.array(poses)


def trajectory_from_poses(poses_cam0: np.ndarray, period: float, T_cam0_imu: np.ndarray,
                          smoothing: float | None = None) -> Trajectory:
    """Follow KITTI ground truth: cam0 poses at times k*period -> IMU trajectory in the IMU(0) frame.

    Positions and Euler angles are fitted with cubic smoothing splines (generalised cross-validation
    picks the smoothing unless given), because interpolating centimetre-level GT noise at 10 Hz
    would turn into metres per second squared of fake acceleration.
    """
    T_imu = invert(T_cam0_imu) @ poses_cam0 @ T_cam0_imu
    T_imu = invert(T_imu[0]) @ T_imu
    t = np.arange(len(T_imu)) * period
    rpy = matrix_to_euler(T_imu[:, :3, :3])
    rpy[:, 2] = np.unwrap(rpy[:, 2])
    pos_s = [make_smoothing_spline(t, T_imu[:, i, 3], lam=smoothing) for i in range(3)]
    rpy_s = [make_smoothing_spline(t, rpy[:, i], lam=smoothing) for i in range(3)]
    # Resample the smoothed curves densely and fit the quintic representation used everywhere.
    margin = 0.2
    tt = np.arange(-margin, t[-1] + margin + 1e-9, 0.02)
    pos = np.stack([s(tt) for s in pos_s], axis=1)
    ang = np.stack([s(tt) for s in rpy_s], axis=1)
    origin = np.stack([s(0.0) for s in pos_s])
    return _fit(tt, pos - origin, ang, step=1)
