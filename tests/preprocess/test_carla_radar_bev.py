"""Radar BEV: cell placement, density, mean height and the Doppler channel of static structure."""

from __future__ import annotations

import numpy as np
import pytest

from admbench.errors import ConfigError
from admbench.preprocess.transforms.radar import RadarBEVParams, radar_bev, radar_to_xyz


def _static_scene(v, n=3000, seed=0):
    """Detections of static structure seen from an ego moving straight ahead at v (alt = 0)."""
    rng = np.random.default_rng(seed)
    az = rng.uniform(-np.radians(15), np.radians(15), n)
    depth = rng.uniform(3.0, 95.0, n)
    alt = np.zeros(n)
    vel = -v * np.cos(alt) * np.cos(az)  # radial relative velocity, positive receding
    return np.stack([vel, az, alt, depth], axis=1).astype(np.float32)


def test_default_grid_shape_and_dtype():
    bev = radar_bev(np.zeros((0, 4), np.float32))
    assert bev.shape == (3, 100, 64) and bev.dtype == np.float16 and not bev.any()


@pytest.mark.parametrize("v", [4.0, 12.5])
def test_doppler_of_static_structure_is_minus_v_cos_azimuth(v):
    det = _static_scene(v)
    p = RadarBEVParams()
    bev = radar_bev(det, p)
    occ = bev[0] > 0
    assert occ.sum() > 200
    rows, cols = np.nonzero(occ)
    xc = p.x_min + (rows + 0.5) * p.resolution
    yc = p.y_min + (cols + 0.5) * p.resolution
    expected = -v * np.cos(np.arctan2(yc, xc))
    # the cell-centre azimuth differs from its detections' azimuths by at most half a cell's angular width
    half_width = np.hypot(p.resolution, p.resolution) / 2 / np.hypot(xc, yc)
    tol = v * np.sin(np.radians(15) + half_width) * half_width + 0.02
    assert np.all(np.abs(bev[2][occ] - expected) <= tol)
    assert np.all(bev[2][~occ] == 0)


def test_cell_means_and_density_match_a_direct_computation():
    det = np.array([[1.0, 0.0, 0.0, 10.2],       # x=10.2, y=0
                    [3.0, 0.0, 0.0, 10.7],       # same cell
                    [-2.0, np.arctan2(5.5, 20.5), np.arcsin(1.0 / np.sqrt(20.5**2 + 5.5**2 + 1)),
                     np.sqrt(20.5**2 + 5.5**2 + 1)],  # x=20.5, y=+5.5 (left), z=1
                    [9.0, 0.0, 0.0, 150.0]], np.float32)  # beyond the grid: dropped
    p = RadarBEVParams(density="count")
    bev = radar_bev(det, p).astype(np.float64)
    assert bev[0].sum() == 3
    r, c = 10, int(np.floor((0 - p.y_min) / p.resolution))
    assert bev[0, r, c] == 2 and bev[2, r, c] == pytest.approx(2.0) and bev[1, r, c] == 0
    r2, c2 = 20, int(np.floor((5.5 - p.y_min) / p.resolution))
    assert c2 > c  # positive azimuth is to the left (+y) in the right-handed frame
    assert bev[0, r2, c2] == 1 and bev[1, r2, c2] == pytest.approx(1.0, abs=1e-2)
    assert bev[2, r2, c2] == pytest.approx(-2.0)
    log = radar_bev(det).astype(np.float64)
    assert log[0, r, c] == pytest.approx(np.log1p(2), rel=1e-3)


def test_radar_to_xyz_matches_spherical_definition():
    det = np.array([[0, 0.3, -0.1, 50.0]])
    x, y, z = radar_to_xyz(det)[0]
    assert np.hypot(np.hypot(x, y), z) == pytest.approx(50.0)
    assert np.arctan2(y, x) == pytest.approx(0.3) and np.arcsin(z / 50) == pytest.approx(-0.1)


def test_options_change_the_grid_and_bad_shapes_are_refused():
    p = RadarBEVParams(x_min=0, x_max=50, y_min=-10, y_max=10, resolution=0.5)
    assert radar_bev(_static_scene(5.0), p).shape == (3, 100, 40)
    with pytest.raises(ValueError, match=r"\(M, 4\)"):
        radar_bev(np.zeros((3, 5)))
    with pytest.raises(ConfigError, match="empty radar BEV grid"):
        RadarBEVParams(resolution=0)
