"""Range-image geometry of a CARLA ray-cast LiDAR: given as options, or estimated from its scans.

CARLA fires ``channels`` lasers at evenly spaced elevations from ``upper_fov`` down to ``lower_fov``
and stores the hits channel-major, without ring or time. The beams therefore show up as sharp peaks
of the elevation histogram: their spacing gives the channel count (a beam that never hits, e.g. one
pointing at the sky, leaves a gap of two spacings and is still counted), the outermost peaks the field
of view, and the azimuth step within a beam the image width.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import numpy as np

from admbench.errors import InputError
from admbench.preprocess.readers.carla_loc.frame_files import lidar_points

if TYPE_CHECKING:
    from admbench.preprocess.readers.carla_loc.sequence import CarlaLocSequence


def _beam_centres(elev_deg: np.ndarray, bin_deg: float) -> np.ndarray:
    lo, hi = float(elev_deg.min()), float(elev_deg.max())
    edges = np.arange(lo - bin_deg, hi + 2 * bin_deg, bin_deg)
    hist, edges = np.histogram(elev_deg, bins=edges)
    occupied = hist >= max(2, int(1e-3 * len(elev_deg)))
    centres = []
    i = 0
    while i < len(hist):
        if not occupied[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(hist) and occupied[j + 1]:
            j += 1
        sel = (elev_deg >= edges[i]) & (elev_deg < edges[j + 1])
        centres.append(float(np.median(elev_deg[sel])))
        i = j + 1
    return np.array(centres)


def estimate_lidar_geometry(scans: Iterable[np.ndarray], bin_deg: float = 0.05) -> dict[str, Any]:
    """Channels, beam elevations and azimuth resolution from a few (N, >=3) scans (right- or left-handed).

    Returns ``channels``, ``beam_fov_up`` / ``beam_fov_down`` (deg, outermost beam elevations),
    ``fov_up`` / ``fov_down`` (deg, widened by half a beam spacing so every beam falls in the middle of
    its range-image row), ``width`` (points per beam per full turn) and ``source = "estimated"``.
    """
    pts = [np.asarray(s)[:, :3].astype(np.float64) for s in scans]
    pts = [p[np.isfinite(p).all(axis=1) & (np.linalg.norm(p, axis=1) > 0.1)] for p in pts]
    if not pts or sum(len(p) for p in pts) < 100:
        raise InputError("too few LiDAR points to estimate the beam layout; give --lidar-height "
                         "(= channels), --fov-up and --fov-down")
    allp = np.concatenate(pts)
    elev = np.degrees(np.arctan2(allp[:, 2], np.hypot(allp[:, 0], allp[:, 1])))
    centres = _beam_centres(elev, bin_deg)
    if len(centres) < 2:
        raise InputError("the LiDAR elevations show a single beam; give --lidar-height (= channels), "
                         "--fov-up and --fov-down")
    spacing = float(np.median(np.diff(centres)))
    channels = int(round((centres[-1] - centres[0]) / spacing)) + 1
    up, down = float(centres[-1]), float(centres[0])
    spacing = (up - down) / (channels - 1)
    # azimuth step within a beam: the smallest common gap between neighbouring hits of one ring
    steps = []
    for p in pts:
        e = np.degrees(np.arctan2(p[:, 2], np.hypot(p[:, 0], p[:, 1])))
        ring = np.round((up - e) / spacing).astype(np.int64)
        az = np.degrees(np.arctan2(p[:, 1], p[:, 0]))
        for r in np.unique(ring):
            a = np.sort(az[ring == r])
            d = np.diff(a)
            d = d[d > 1e-4]
            if len(d) >= 8:
                steps.append(np.percentile(d, 10))
    width = int(round(360.0 / float(np.median(steps)))) if steps else 0
    if width <= 0:
        raise InputError("cannot estimate the LiDAR azimuth resolution; give --lidar-width")
    return {"channels": channels, "beam_fov_up": up, "beam_fov_down": down,
            "fov_up": up + spacing / 2, "fov_down": down - spacing / 2, "width": width, "source": "estimated"}


def lidar_projection_params(geometry: dict[str, Any]) -> dict[str, Any]:
    """The `lidar` transform parameters (range-image H, W, FOV in degrees) for this dataset's LiDAR."""
    return {"height": int(geometry["channels"]), "width": int(geometry["width"]),
            "fov_up_deg": float(geometry["fov_up"]), "fov_down_deg": float(geometry["fov_down"])}


def lidar_geometry(sources: list[CarlaLocSequence], configs: dict[str, Any], channels: int | None,
                   fov_up: float | None, fov_down: float | None, width: int | None,
                   warnings: list[str]) -> dict[str, Any]:
    """Range-image H / W / FOV: CLI values win, the rest is estimated from a few clear-weather scans."""
    given = {"channels": channels, "fov_up": fov_up, "fov_down": fov_down, "width": width}
    if all(v is not None for v in given.values()):
        return {**given, "source": "options"}
    src = next((s for s in sources if s.lidar_source == "shared"), sources[0])
    n = len(src.files["lidar"])
    picks = sorted({0, n // 2, n - 1})
    est = estimate_lidar_geometry(lidar_points(src.files["lidar"][i], src.input_handedness, i) for i in picks)
    for cfg in configs.values():
        c = ((cfg or {}).get("lidar") or {}).get("channels") if isinstance(cfg, dict) else None
        if c is not None and int(c) != est["channels"]:
            warnings.append(f"LiDAR channels estimated from the scans ({est['channels']}) differ from "
                            f"sensor_config.yaml ({c}); pass --lidar-height (= channels) to choose")
            break
    out = {k: (v if v is not None else est[k]) for k, v in given.items()}
    out["source"] = "options+estimated" if any(v is not None for v in given.values()) else "estimated"
    out["estimate"] = est
    return out
