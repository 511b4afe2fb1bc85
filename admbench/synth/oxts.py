"""OXTS packets (the 30 fields of KITTI raw oxts/data/*.txt) consistent with a trajectory and IMU samples.

Position is written through the exact inverse of the devkit's Mercator projection
(convertOxtsToPose / pykitti), so pykitti's oxts poses reproduce the trajectory; velocities and
attitude are the true ones (the OXTS RT3003 is a GPS/INS whose solution is the ground truth), the
accelerations and angular rates are the noisy IMU measurements.
"""

from __future__ import annotations

import numpy as np

from admbench.synth.imu import ImuSamples
from admbench.synth.trajectory import Trajectory

EARTH_RADIUS = 6378137.0
LAT0, LON0, ALT0 = 49.011, 8.4233, 113.0
"""Geodetic origin of the synthetic drives (Karlsruhe, where KITTI was recorded)."""

DATAFORMAT = """lat:   latitude of the oxts-unit (deg)
lon:   longitude of the oxts-unit (deg)
alt:   altitude of the oxts-unit (m)
roll:  roll angle (rad),    0 = level, positive = left side up,      range: -pi   .. +pi
pitch: pitch angle (rad),   0 = level, positive = front down,        range: -pi/2 .. +pi/2
yaw:   heading (rad),       0 = east,  positive = counter clockwise, range: -pi   .. +pi
vn:    velocity towards north (m/s)
ve:    velocity towards east (m/s)
vf:    forward velocity, i.e. parallel to earth-surface (m/s)
vl:    leftward velocity, i.e. parallel to earth-surface (m/s)
vu:    upward velocity, i.e. perpendicular to earth-surface (m/s)
ax:    acceleration in x, i.e. in direction of vehicle front (m/s^2)
ay:    acceleration in y, i.e. in direction of vehicle left (m/s^2)
az:    acceleration in z, i.e. in direction of vehicle top (m/s^2)
af:    forward acceleration (m/s^2)
al:    leftward acceleration (m/s^2)
au:    upward acceleration (m/s^2)
wx:    angular rate around x (rad/s)
wy:    angular rate around y (rad/s)
wz:    angular rate around z (rad/s)
wf:    angular rate around forward axis (rad/s)
wl:    angular rate around leftward axis (rad/s)
wu:    angular rate around upward axis (rad/s)
pos_accuracy:  velocity accuracy (north/east in m)
vel_accuracy:  velocity accuracy (north/east in m/s)
navstat:       navigation status (see navstat_to_string)
numsats:       number of satellites tracked by primary GPS receiver
posmode:       position mode of primary GPS receiver (see gps_mode_to_string)
velmode:       velocity mode of primary GPS receiver (see gps_mode_to_string)
orimode:       orientation mode of primary GPS receiver (see gps_mode_to_string)
"""


def mercator_inverse(xyz: np.ndarray, lat0: float = LAT0, lon0: float = LON0, alt0: float = ALT0) -> np.ndarray:
    """World (east, north, up) metres from the origin -> (lat, lon, alt), inverting the devkit's projection
    with the scale cos(lat0) that pykitti takes from the first packet."""
    scale = np.cos(np.deg2rad(lat0))
    mx0 = scale * np.deg2rad(lon0) * EARTH_RADIUS
    my0 = scale * EARTH_RADIUS * np.log(np.tan(np.pi * (90.0 + lat0) / 360.0))
    lon = np.rad2deg((mx0 + xyz[:, 0]) / (scale * EARTH_RADIUS))
    lat = 360.0 / np.pi * np.arctan(np.exp((my0 + xyz[:, 1]) / (scale * EARTH_RADIUS))) - 90.0
    return np.stack([lat, lon, alt0 + xyz[:, 2]], axis=1)


def _heading_frame(yaw: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """World vectors -> (forward, left, up) axes of the heading-only (earth-surface aligned) frame."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * vec[:, 0] + s * vec[:, 1], -s * vec[:, 0] + c * vec[:, 1], vec[:, 2]], axis=1)


def oxts_packets(traj: Trajectory, imu: ImuSamples, rng: np.random.Generator, origin: np.ndarray) -> np.ndarray:
    """(N, 30) OXTS fields at the IMU sample times; ``origin`` is the world point placed at (LAT0, LON0, ALT0)."""
    t = imu.time
    pos = traj.pos(t) - origin
    rpy = traj.rpy(t)
    yaw = np.arctan2(np.sin(rpy[:, 2]), np.cos(rpy[:, 2]))
    R = traj.rotation(t)
    vel = traj.pos(t, 1)
    f_world = np.einsum("nij,nj->ni", R, imu.acc)
    w_world = np.einsum("nij,nj->ni", R, imu.gyro)
    n = len(t)
    out = np.zeros((n, 30))
    out[:, 0:3] = mercator_inverse(pos)
    out[:, 3], out[:, 4], out[:, 5] = rpy[:, 0], rpy[:, 1], yaw
    out[:, 6], out[:, 7] = vel[:, 1], vel[:, 0]
    out[:, 8:11] = _heading_frame(yaw, vel)
    out[:, 11:14] = imu.acc
    out[:, 14:17] = _heading_frame(yaw, f_world)
    out[:, 17:20] = imu.gyro
    out[:, 20:23] = _heading_frame(yaw, w_world)
    out[:, 23] = rng.uniform(0.02, 0.06, n)
    out[:, 24] = rng.uniform(0.01, 0.03, n)
    out[:, 25] = 4
    out[:, 26] = int(rng.integers(8, 12))
    out[:, 27:30] = 6
    return out


def format_packet(row: np.ndarray) -> str:
    """One oxts data line: 25 floats then 5 integers, as in the KITTI files."""
    return " ".join(f"{v:.14g}" for v in row[:25]) + " " + " ".join(str(int(v)) for v in row[25:]) + "\n"
