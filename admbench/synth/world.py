"""A seeded procedural street scene built around the ego path: ground, buildings, poles, trees, cars.

Everything is a triangle mesh assembled with numpy (instances of small template meshes), with one
albedo, LiDAR reflectivity and CARLA semantic tag per triangle, so the sensors can look surface
properties up from the ray caster's primitive ids. Moving vehicles drive along the ego road at
constant speed in the lanes beside the ego lane and are meshed per instant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from admbench.synth.raycast import CastScene, build_scene
from admbench.synth.sensor_defaults import MOVING_PER_KM
from admbench.synth.street_detail import Buildings, facade_relief, kerb_objects
from admbench.synth.trajectory import Trajectory
from admbench.synth.tunnel import tunnel_shell
from admbench.synth.world_meshes import BOX, PRISM, SPHERE, MeshParts, instances

# CARLA semantic tags, pre-0.9.14 table (what CARLA-Loc's seg_lidar uses).
(TAG_UNLABELED, TAG_BUILDING, TAG_OTHER, TAG_POLE, TAG_ROAD, TAG_SIDEWALK, TAG_VEGETATION,
 TAG_CAR) = 0, 1, 3, 5, 7, 8, 9, 10

ROAD_HALF_WIDTH = 7.5   # m: ego lane at 0, oncoming lane at +3.5 m, overtaking lane at -3.5 m
SIDEWALK_EDGE = 9.5     # m from the path


SCENES = ("street", "tunnel")
"""street: buildings, trees, poles, parked and moving cars; tunnel: walls and a ceiling only (degenerate)."""


@dataclass(frozen=True)
class WorldOptions:
    """Density and size knobs of the scene.

    The defaults make scan matching well posed everywhere, as on real streets: KISS-ICP drifts
    0.2-1.3 % t_rel on the demo's ten drives (docs/benchmark.md has the table). The street before these
    knobs existed (a valley-shaped terrain, flat facades, sparse kerbs) is ``WorldOptions.plain()``: there
    KISS-ICP stalled where every position along the road looks the same (1-58 % on the same drives,
    26-44 % on 200-frame ones).
    """

    scene: str = "street"
    building_spacing: float = 12.0     # m between building slots along each side
    building_probability: float = 0.6  # gaps between buildings show their side walls
    tree_spacing: float = 5.0
    tree_probability: float = 0.8
    pole_spacing: float = 15.0
    parked_spacing: float = 7.0
    parked_probability: float = 0.7
    moving_per_km: float = MOVING_PER_KM       # moving vehicles per km of road
    corridor: float = 110.0            # m of ground modelled either side of the path
    ground_cell: float = 2.0           # m
    terrain_slope: float = 0.0         # rise of the ground per m beyond the sidewalk (> 0: a valley around the road)
    ground_roughness: float = 0.15     # m, std of the ground's height beyond the sidewalk (grass, verges)
    road_roughness: float = 0.04       # m, std of the road's and sidewalk's height (wear, patches, camber)
    facade_spacing: float = 3.0        # m between pilasters/bays on road-facing facades (0: flat facades)
    kerb_object_spacing: float = 4.0   # m between kerb-side slots for signs, bollards, boxes (0: none)
    kerb_object_probability: float = 0.8

    @classmethod
    def plain(cls, **overrides) -> WorldOptions:
        """The street without its detail: flat facades, a valley terrain, sparse kerbs (degenerate for LiDAR)."""
        base = dict(building_probability=0.85, tree_spacing=8.0, tree_probability=0.6, pole_spacing=30.0,
                    parked_spacing=10.0, parked_probability=0.35, terrain_slope=0.04, ground_roughness=0.0,
                    road_roughness=0.0, facade_spacing=0.0, kerb_object_spacing=0.0, kerb_object_probability=0.6)
        return cls(**{**base, **overrides})


class Path:
    """The ego path resampled by arc length: road height and heading at any station."""

    def __init__(self, traj: Trajectory, body_height: float, step: float = 0.5):
        t = np.arange(traj.t_min, traj.t_max, 0.02)
        p = traj.pos(t)
        seg = np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        keep = np.concatenate([[True], np.diff(s) > 1e-6])
        s, p = s[keep], p[keep]
        self.length = float(s[-1])
        self.s = np.arange(0.0, self.length, step)
        self.xyz = np.stack([np.interp(self.s, s, p[:, i]) for i in range(3)], axis=1)
        self.xyz[:, 2] -= body_height
        d = np.gradient(self.xyz[:, :2], axis=0)
        self.heading = np.arctan2(d[:, 1], d[:, 0])
        self.tree = cKDTree(self.xyz[:, :2])

    def at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Road point (..., 3) and heading at stations s (m)."""
        xyz = np.stack([np.interp(s, self.s, self.xyz[:, i]) for i in range(3)], axis=-1)
        h = np.interp(s, self.s, np.unwrap(self.heading))
        return xyz, h

    def offset(self, s: np.ndarray, lateral: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points ``lateral`` m left of the road at stations s, and the local heading."""
        xyz, h = self.at(s)
        return xyz + np.stack([-np.sin(h), np.cos(h), np.zeros_like(h)], axis=-1) * lateral[..., None], h

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        """Distance (m) from points to the nearest part of the path, and the road height there."""
        d, _ = self.tree.query(xy)
        return d

    def road_height(self, xy: np.ndarray) -> np.ndarray:
        _, i = self.tree.query(xy)
        return self.xyz[i, 2]


@dataclass(frozen=True)
class MovingVehicles:
    """Cars driving along the road at constant speed: station s0 + v t, at a lateral lane offset."""

    s0: np.ndarray
    speed: np.ndarray      # m/s along the path direction (negative = oncoming)
    lateral: np.ndarray    # m left of the path
    size: np.ndarray       # (N, 3) length, width, height
    colour: np.ndarray     # (N, 3)


class World:
    """Static scene mesh + moving vehicles, with ray-casting scenes ready for the sensors."""

    def __init__(self, traj: Trajectory, rng: np.random.Generator, body_height: float,
                 options: WorldOptions = WorldOptions(), dynamic: bool = True):
        if options.scene not in SCENES:
            raise ValueError(f"unknown scene {options.scene!r}; known: {', '.join(SCENES)}")
        self.trajectory = traj
        self.path = Path(traj, body_height)
        self.options = options
        parts = MeshParts()
        # Roughness and detail from streams of their own, spawned without drawing from rng: each can be
        # turned off without moving anything else of the world.
        relief, detail = (np.random.default_rng(s) for s in rng.bit_generator.seed_seq.spawn(2))
        self._ground(parts, rng, relief)
        if options.scene == "tunnel":
            self.buildings = Buildings(*(np.zeros((0, 3)),) + (np.zeros(0),) * 5)
            tunnel_shell(parts, self.path.xyz, self.path.heading, rng)
        else:
            self._buildings(parts, rng)
            self._street_furniture(parts, rng)
            self._street_detail(parts, detail)
        self.static = parts.mesh()
        self.static_scene = build_scene([self.static], [None])
        self.moving = self._moving(rng) if dynamic else None

    # -- static content ------------------------------------------------------------------------
    def _ground(self, parts: MeshParts, rng: np.random.Generator, relief: np.random.Generator) -> None:
        o, c = self.options, self.options.ground_cell
        lo = self.path.xyz[:, :2].min(0) - o.corridor
        hi = self.path.xyz[:, :2].max(0) + o.corridor
        area = np.prod(hi - lo)
        c = max(c, float(np.sqrt(area / 1.5e6)))  # bound the vertex count for very long drives
        gx, gy = np.arange(lo[0], hi[0] + c, c), np.arange(lo[1], hi[1] + c, c)
        X, Y = np.meshgrid(gx, gy, indexing="xy")
        xy = np.stack([X.ravel(), Y.ravel()], axis=1)
        dist, idx = self.path.tree.query(xy, distance_upper_bound=o.corridor + 2 * c)
        near = np.isfinite(dist)
        z = np.zeros(len(xy))
        z[near] = self.path.xyz[idx[near], 2] + o.terrain_slope * np.maximum(dist[near] - SIDEWALK_EDGE, 0.0)
        z[near & (dist > ROAD_HALF_WIDTH)] += 0.12  # kerb
        if o.ground_roughness > 0 or o.road_roughness > 0:
            verge = near & (dist > SIDEWALK_EDGE + c)
            z[near] += relief.normal(0.0, 1.0, int(near.sum())) * np.where(verge[near], o.ground_roughness,
                                                                            o.road_roughness)
        verts = np.c_[xy, z]
        nx = len(gx)
        i, j = np.meshgrid(np.arange(len(gy) - 1), np.arange(nx - 1), indexing="ij")
        a = (i * nx + j).ravel()
        quads = np.stack([a, a + 1, a + nx + 1, a + nx], axis=1)
        ok = near[quads].all(axis=1)
        quads = quads[ok]
        tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
        centroid_d = self.path.clearance(verts[tris].mean(axis=1)[:, :2])
        tag = np.where(centroid_d < ROAD_HALF_WIDTH, TAG_ROAD,
                       np.where(centroid_d < SIDEWALK_EDGE, TAG_SIDEWALK, TAG_OTHER))
        albedo = np.array([[0.30, 0.42, 0.20], [0.23, 0.23, 0.24], [0.56, 0.54, 0.50]])[
            np.where(tag == TAG_ROAD, 1, np.where(tag == TAG_SIDEWALK, 2, 0))]
        albedo = albedo * rng.uniform(0.85, 1.15, (len(tris), 1))
        refl = np.select([tag == TAG_ROAD, tag == TAG_SIDEWALK], [0.28, 0.36], 0.42) * rng.uniform(0.8, 1.2, len(tris))
        parts.add(verts, tris, albedo, refl, tag)

    def _slots(self, rng, spacing, probability, offsets_lo, offsets_hi, min_clear):
        """Candidate positions on both sides of the path, kept where nothing of the road is closer than min_clear."""
        s = np.arange(spacing / 2, self.path.length, spacing)
        s = np.concatenate([s, s])
        side = np.concatenate([np.ones(len(s) // 2), -np.ones(len(s) // 2)])
        s = s + rng.uniform(-0.3, 0.3, len(s)) * spacing
        lateral = side * rng.uniform(offsets_lo, offsets_hi, len(s))
        keep = rng.random(len(s)) < probability
        centre, heading = self.path.offset(np.clip(s, 0, self.path.length), lateral)
        keep &= self.path.clearance(centre[:, :2]) >= np.minimum(np.abs(lateral), min_clear) - 0.5
        return centre[keep], heading[keep], lateral[keep]

    def _buildings(self, parts: MeshParts, rng) -> None:
        o = self.options
        n_try = 2 * int(self.path.length / o.building_spacing + 1)
        width = rng.uniform(8, 20, n_try)
        depth = rng.uniform(7, 15, n_try)
        height = rng.uniform(5, 20, n_try)
        setback = rng.uniform(12.5, 17, n_try)
        s = np.tile(np.arange(o.building_spacing / 2, self.path.length + 1e-9, o.building_spacing), 2)[:n_try]
        side = np.where(np.arange(n_try) < n_try // 2, 1.0, -1.0)
        n = min(len(s), n_try)
        s, side, width, depth, height, setback = s[:n], side[:n], width[:n], depth[:n], height[:n], setback[:n]
        lateral = side * (setback + depth / 2)
        centre, heading = self.path.offset(s, lateral)
        half_diag = 0.5 * np.hypot(width, depth)
        keep = (rng.random(n) < o.building_probability) & (self.path.clearance(centre[:, :2]) > half_diag + 8.0)
        centre, heading, width, depth, height = centre[keep], heading[keep], width[keep], depth[keep], height[keep]
        base = self.path.road_height(centre[:, :2]) - 1.0
        centre = np.c_[centre[:, :2], base + (height + 1.0) / 2]
        self.buildings = Buildings(centre, heading, width, depth, height, np.sign(lateral[keep]))
        verts, tris = instances(BOX, np.c_[width, depth, height + 1.0], heading, centre)
        palette = np.array([[0.62, 0.55, 0.47], [0.75, 0.72, 0.66], [0.55, 0.35, 0.28], [0.45, 0.47, 0.50],
                            [0.80, 0.76, 0.60], [0.36, 0.33, 0.30]])
        colour = palette[rng.integers(0, len(palette), len(centre))] * rng.uniform(0.85, 1.1, (len(centre), 1))
        parts.add(verts, tris, colour, rng.uniform(0.25, 0.6, len(centre)), TAG_BUILDING, texture=1, per_instance=12)

    def _street_furniture(self, parts: MeshParts, rng) -> None:
        o = self.options
        # Poles (street lights) just behind the kerb.
        c, h, _ = self._slots(rng, o.pole_spacing, 1.0, 8.8, 9.2, 8.3)
        if len(c):
            hgt = rng.uniform(6.0, 8.5, len(c))
            base = np.c_[c[:, :2], self.path.road_height(c[:, :2])]
            v, f = instances(PRISM, np.c_[np.full(len(c), 0.12), np.full(len(c), 0.12), hgt], h, base)
            parts.add(v, f, np.tile([0.55, 0.55, 0.57], (len(c), 1)), np.full(len(c), 0.55), TAG_POLE,
                      per_instance=len(PRISM[1]))
        # Trees: trunk + crown.
        c, h, _ = self._slots(rng, o.tree_spacing, o.tree_probability, 10.0, 13.0, 9.5)
        if len(c):
            n = len(c)
            base = np.c_[c[:, :2], self.path.road_height(c[:, :2])]
            trunk_h = rng.uniform(2.0, 3.5, n)
            v, f = instances(PRISM, np.c_[np.full(n, 0.2), np.full(n, 0.2), trunk_h + 0.5], h, base)
            parts.add(v, f, np.tile([0.33, 0.24, 0.15], (n, 1)), np.full(n, 0.4),
                      TAG_VEGETATION, per_instance=len(PRISM[1]))
            r = rng.uniform(1.5, 3.0, n)
            crown = np.c_[base[:, :2], base[:, 2] + trunk_h + 0.8 * r]
            v, f = instances(SPHERE, np.c_[r, r, 0.9 * r], h, crown)
            green = np.array([0.16, 0.38, 0.12]) * rng.uniform(0.7, 1.3, (n, 1))
            parts.add(v, f, green, rng.uniform(0.3, 0.5, n), TAG_VEGETATION, per_instance=len(SPHERE[1]))
        # Parked cars along both kerbs.
        c, h, lat = self._slots(rng, o.parked_spacing, o.parked_probability, 6.2, 6.4, 5.5)
        if len(c):
            self._cars(parts, rng, c, h)

    def _street_detail(self, parts: MeshParts, rng) -> None:
        """Facade relief and kerb-side objects (``admbench.synth.street_detail``), from their own stream."""
        o = self.options
        facade_relief(parts, rng, self.buildings, o.facade_spacing)
        if o.kerb_object_spacing > 0:
            c, h, _ = self._slots(rng, o.kerb_object_spacing, o.kerb_object_probability, 8.3, 9.3, 8.0)
            kerb_objects(parts, rng, c, h, self.path.road_height(c[:, :2]) + 0.12)

    def _cars(self, parts: MeshParts, rng, centre_xy: np.ndarray, heading: np.ndarray,
              size: np.ndarray | None = None, colour: np.ndarray | None = None) -> None:
        n = len(centre_xy)
        if size is None:
            size = np.c_[rng.uniform(3.8, 4.8, n), rng.uniform(1.7, 1.9, n), rng.uniform(1.4, 1.6, n)]
        if colour is None:
            colour = rng.uniform(0.1, 0.9, (n, 3))
        road = self.path.road_height(centre_xy[:, :2])
        body_h = 0.55 * size[:, 2]
        v, f = instances(BOX, np.c_[size[:, 0], size[:, 1], body_h], heading,
                         np.c_[centre_xy[:, :2], road + 0.2 + body_h / 2])
        parts.add(v, f, colour, np.full(n, 0.7), TAG_CAR, per_instance=12)
        cab_h = size[:, 2] - body_h - 0.2
        v, f = instances(BOX, np.c_[0.55 * size[:, 0], 0.9 * size[:, 1], cab_h], heading,
                         np.c_[centre_xy[:, :2], road + 0.2 + body_h + cab_h / 2])
        parts.add(v, f, colour * 0.5, np.full(n, 0.35), TAG_CAR, per_instance=12)

    # -- moving vehicles -----------------------------------------------------------------------
    def _moving(self, rng) -> MovingVehicles:
        n = int(round(self.options.moving_per_km * self.path.length / 1000.0))
        oncoming = rng.random(n) < 0.5
        speed = rng.uniform(6.0, 14.0, n) * np.where(oncoming, -1.0, 1.0)
        lateral = np.where(oncoming, 3.5, -3.5)
        s0 = rng.uniform(0.0, self.path.length, n)
        size = np.c_[rng.uniform(3.8, 4.8, n), rng.uniform(1.7, 1.9, n), rng.uniform(1.4, 1.6, n)]
        return MovingVehicles(s0, speed, lateral, size, rng.uniform(0.1, 0.9, (n, 3)))

    def vehicle_states(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Indices of vehicles on the road at time t, their centres (on the road), headings, velocities."""
        m = self.moving
        s = m.s0 + m.speed * t
        on = (s > 0) & (s < self.path.length)
        idx = np.nonzero(on)[0]
        centre, heading = self.path.offset(s[idx], m.lateral[idx])
        heading = heading + np.where(m.speed[idx] < 0, np.pi, 0.0)
        h = 0.05
        ahead, _ = self.path.offset(np.clip(s[idx] + m.speed[idx] * h, 0, self.path.length), m.lateral[idx])
        behind, _ = self.path.offset(np.clip(s[idx] - m.speed[idx] * h, 0, self.path.length), m.lateral[idx])
        return idx, centre, heading, (ahead - behind) / (2 * h)

    def scene_at(self, t: float) -> CastScene:
        """Ray-casting scene at time t: the static world plus the moving vehicles on the road then.

        The cars carry per-triangle velocities (for Doppler); without cars it is the static scene.
        """
        if self.moving is None or len(self.moving.s0) == 0:
            return self.static_scene
        idx, centre, heading, vel = self.vehicle_states(t)
        if len(idx) == 0:
            return self.static_scene
        parts = MeshParts()
        self._cars(parts, None, centre, heading, self.moving.size[idx], self.moving.colour[idx])
        mesh = parts.mesh()
        tri_vel = np.concatenate([np.repeat(vel, 12, axis=0), np.repeat(vel, 12, axis=0)])
        assert len(tri_vel) == len(mesh.triangles) == 24 * len(idx)
        return build_scene([self.static, mesh], [None, tri_vel], self.static_scene.scenes)
