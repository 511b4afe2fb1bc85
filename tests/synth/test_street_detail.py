"""The synthetic street: detail that makes scan matching well posed, drawn apart from the rest; the tunnel scene."""

from __future__ import annotations

import numpy as np
import pytest

from admbench.synth.common import stream
from admbench.synth.trajectory import procedural_trajectory
from admbench.synth.world import World, WorldOptions


def _world(options: WorldOptions, seed: int = 3, seconds: float = 20.0) -> World:
    traj = procedural_trajectory(seconds, stream(seed, "trajectory", "t"))
    return World(traj, stream(seed, "world", "t"), 1.0, options, dynamic=False)


def test_detail_is_added_after_the_plain_street_and_moves_nothing_of_it():
    plain = _world(WorldOptions.plain()).static
    detailed = _world(WorldOptions.plain(facade_spacing=3.0, kerb_object_spacing=4.0)).static
    nv, nt = len(plain.vertices), len(plain.triangles)
    assert len(detailed.triangles) > nt + 1000
    assert np.array_equal(detailed.vertices[:nv], plain.vertices)
    assert np.array_equal(detailed.triangles[:nt], plain.triangles)
    assert np.array_equal(detailed.tag[:nt], plain.tag) and np.array_equal(detailed.albedo[:nt], plain.albedo)


def test_roughness_moves_only_the_ground_heights():
    flat = _world(WorldOptions(ground_roughness=0.0, road_roughness=0.0)).static
    rough = _world(WorldOptions()).static
    assert np.array_equal(flat.triangles, rough.triangles)
    dz = rough.vertices[:, 2] - flat.vertices[:, 2]
    assert np.array_equal(rough.vertices[:, :2], flat.vertices[:, :2])
    assert 0.03 < float(np.std(dz[dz != 0])) < 0.2
    assert np.count_nonzero(dz) < len(dz)   # buildings, trees, cars keep their heights


def test_the_tunnel_is_walls_and_a_ceiling_over_the_road_and_nothing_else():
    from admbench.synth.world import TAG_BUILDING, TAG_OTHER, TAG_ROAD, TAG_SIDEWALK

    world = _world(WorldOptions(scene="tunnel"))
    tags = set(np.unique(world.static.tag).tolist())
    assert tags == {TAG_ROAD, TAG_SIDEWALK, TAG_OTHER, TAG_BUILDING}   # no poles, trees, cars
    wall = world.static.tag == TAG_BUILDING
    corners = world.static.vertices[world.static.triangles[wall]].reshape(-1, 3)
    lateral = world.path.clearance(corners[:, :2])
    assert np.allclose(lateral[lateral > 1.0], 8.5, atol=0.3)        # walls 8.5 m either side of the path
    assert corners[:, 2].max() - world.path.xyz[:, 2].max() <= 6.0 + 1e-3


def test_unknown_scene_is_refused_by_name():
    with pytest.raises(ValueError, match="unknown scene 'canyon'; known: street, tunnel"):
        _world(WorldOptions(scene="canyon"))
