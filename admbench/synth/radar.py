"""CARLA's radar model by ray casting: random rays in the FOV cone, detections (velocity, azimuth, altitude, depth).

As in CARLA's Radar.cpp: per ray, radius r ~ U(0,1) and angle a ~ U(0, 2 pi) give the end point
(range, tan(hfov/2) range r cos a, tan(vfov/2) range r sin a) in the sensor frame, so detections
gather near the boresight; velocity is the radial relative velocity dot(v_target - v_radar, ray),
positive when receding, so static structure reads minus the radar's own velocity along the ray.
Angles here are in the right-handed sensor frame (azimuth positive to the left); the CARLA-Loc
writer flips azimuth to CARLA's convention (positive to the right).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from admbench.synth.common import rotate
from admbench.synth.raycast import CastScene, cast
from admbench.synth.trajectory import Trajectory


@dataclass(frozen=True)
class RadarModel:
    horizontal_fov: float = 30.0     # deg (CARLA default)
    vertical_fov: float = 30.0       # deg
    range: float = 100.0             # m
    points_per_second: int = 1500    # CARLA default
    rate: float = 10.0               # Hz


@dataclass(frozen=True)
class RadarDetections:
    velocity: np.ndarray   # (M,) m/s, positive receding
    azimuth: np.ndarray    # (M,) rad, right-handed sensor frame (positive left)
    altitude: np.ndarray   # (M,) rad
    depth: np.ndarray      # (M,) m
    tag: np.ndarray        # (M,) semantic tag of the hit (for checks)


def detect(scene: CastScene, traj: Trajectory, T_body_radar: np.ndarray, t: float, model: RadarModel,
           rng: np.random.Generator) -> RadarDetections:
    n = int(model.points_per_second / model.rate)
    r, a = rng.random(n), rng.uniform(0.0, 2 * np.pi, n)
    end = np.stack([np.full(n, model.range),
                    np.tan(np.deg2rad(model.horizontal_fov) / 2) * model.range * r * np.cos(a),
                    np.tan(np.deg2rad(model.vertical_fov) / 2) * model.range * r * np.sin(a)], axis=1)
    d = end / np.linalg.norm(end, axis=1, keepdims=True)
    T = traj.pose(np.array([t]))[0] @ T_body_radar
    dw = rotate(d, T[:3, :3])
    hits = cast(scene, T[:3, 3], dw)
    idx = hits.index
    keep = hits.t[idx] <= model.range
    idx = idx[keep]
    # Radar velocity: body velocity plus omega x lever arm, in the world.
    R_wb = traj.rotation(np.array([t]))[0]
    omega_w = R_wb @ traj.angular_velocity_body(np.array([t]))[0]
    lever = R_wb @ T_body_radar[:3, 3]
    v_radar = traj.pos(np.array([t]), 1)[0] + np.cross(omega_w, lever)
    v_rel = hits.velocity[keep] - v_radar
    ds = d[idx]
    return RadarDetections(np.einsum("ij,ij->i", v_rel, dw[idx]), np.arctan2(ds[:, 1], ds[:, 0]),
                           np.arctan2(ds[:, 2], np.hypot(ds[:, 0], ds[:, 1])), hits.t[idx], hits.tag[keep])
