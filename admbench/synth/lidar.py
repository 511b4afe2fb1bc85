"""Rotating multi-beam LiDAR by ray casting: one cast per sweep, per-column sensor poses.

A spinning sensor (KITTI's HDL-64E) fires column c at its own time within the sweep, so its raw
points are distorted by ego motion exactly as real raw scans are; compensating them into the sensor
frame at the reference time gives KITTI odometry's motion-compensated scans. A CARLA LiDAR is a
snapshot: pass the same time for every column.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from admbench.geometry.se3 import invert
from admbench.synth.common import rotate
from admbench.synth.raycast import CastScene, Hits, cast
from admbench.synth.trajectory import Trajectory


def hdl64e_elevations(beams: int = 64) -> np.ndarray:
    """Beam elevations (rad), highest first: HDL-64E upper block +2.0..-8.33 deg (1/3 deg), lower -8.83..-24.8 deg."""
    full = np.concatenate([np.linspace(2.0, -8.33, 32), np.linspace(-8.83, -24.8, 32)])
    return np.deg2rad(np.interp(np.linspace(0, 63, beams), np.arange(64), full))


def uniform_elevations(channels: int, upper_fov: float, lower_fov: float) -> np.ndarray:
    """CARLA's laser table: laser i at upper - i (upper - lower) / (channels - 1) degrees, in rad."""
    return np.deg2rad(upper_fov - np.arange(channels) * (upper_fov - lower_fov) / max(channels - 1, 1))


@dataclass(frozen=True)
class LidarNoise:
    range_sigma: float = 0.02         # m, HDL-64E spec: < 2 cm
    intensity_sigma: float = 0.02
    min_range: float = 2.5            # m, returns from the ego car body are removed
    max_range: float = 80.0           # m: KITTI scans end at ~80 m (rated 120 m; dark far targets drop out)
    dropout: float = 0.01             # random missing returns


@dataclass
class Sweep:
    """One sweep, all rays beam-major (beam 0 = highest); ``valid`` marks returns kept."""

    valid: np.ndarray          # (B*W,) bool
    ring: np.ndarray           # (B*W,) beam index
    column: np.ndarray         # (B*W,) column index
    range: np.ndarray          # (B*W,) m (noisy), inf for misses
    dirs_sensor: np.ndarray    # (B*W, 3) unit ray directions in the sensor frame at the column time
    points_raw: np.ndarray     # (B*W, 3) in the sensor frame at each column's time (not compensated)
    points_ref: np.ndarray     # (B*W, 3) in the sensor frame at the reference time (compensated)
    points_world: np.ndarray   # (B*W, 3)
    intensity: np.ndarray      # (B*W,) 0..1
    hits: Hits


def sweep(scene: CastScene, traj: Trajectory, T_body_sensor: np.ndarray, elevations: np.ndarray,
          azimuths: np.ndarray, times: np.ndarray, t_ref: float, noise: LidarNoise,
          rng: np.random.Generator) -> Sweep:
    """Cast every beam at every column; column c at azimuth azimuths[c] (rad, CCW from x) and time times[c].

    ``scene`` is world.scene_at(t_ref): moving cars are frozen at the reference time of the sweep."""
    B, W = len(elevations), len(azimuths)
    T_ws = traj.pose(times) @ T_body_sensor                     # (W, 4, 4)
    ce = np.cos(elevations)[:, None]
    d = np.stack([ce * np.cos(azimuths)[None], ce * np.sin(azimuths)[None],
                  np.broadcast_to(np.sin(elevations)[:, None], (B, W))], axis=-1)  # (B, W, 3)
    dw = np.einsum("wij,bwj->bwi", T_ws[:, :3, :3], d)
    origins = np.broadcast_to(T_ws[None, :, :3, 3], (B, W, 3))
    hits = cast(scene, origins.reshape(-1, 3), dw.reshape(-1, 3))
    n = B * W
    r = hits.t + rng.normal(0.0, noise.range_sigma, n)
    valid = hits.hit & (r >= noise.min_range) & (r <= noise.max_range) & (rng.random(n) >= noise.dropout)
    r = np.where(valid, r, np.inf)
    rr = np.where(valid, r, 0.0)
    d = d.reshape(-1, 3)
    dw = dw.reshape(-1, 3)
    pw = origins.reshape(-1, 3) + rr[:, None] * dw
    T_sw_ref = invert(traj.pose(np.array([t_ref]))[0] @ T_body_sensor)
    p_ref = rotate(pw, T_sw_ref[:3, :3]) + T_sw_ref[:3, 3]
    refl = np.zeros(n)
    cos_inc = np.zeros(n)
    refl[hits.index] = hits.reflectivity
    cos_inc[hits.index] = np.abs(np.einsum("ij,ij->i", hits.normal, dw[hits.index]))
    inten = refl * (0.55 + 0.45 * cos_inc) * np.exp(-0.002 * rr)
    inten = np.clip(inten + rng.normal(0.0, noise.intensity_sigma, n), 0.0, 0.99)
    ring, column = np.divmod(np.arange(n), W)
    return Sweep(valid, ring, column, r, d, rr[:, None] * d, p_ref, pw, np.round(inten, 2), hits)


def spinning_columns(columns: int, t_frame: float, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Azimuths and fire times of a clockwise sweep that starts facing backwards and faces forward at t_frame."""
    frac = (np.arange(columns) + 0.5) / columns
    return np.pi - 2 * np.pi * frac, t_frame + (frac - 0.5) * period
