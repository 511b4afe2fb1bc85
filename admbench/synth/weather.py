"""Seeded sensor degradations for CARLA-Loc's weathers (ClearNoon, FoggyNoon, RainyNight).

FoggyNoon: Koschmieder extinction alpha = 3.912 / visibility. Camera: I = I0 t + A (1 - t) with
t = exp(-alpha d) (contrast loss towards the air light A). LiDAR: two-way attenuation of the
return, I = I0 exp(-2 alpha r); returns below the detection threshold vanish, so range shrinks.
RainyNight: camera gain drops to night level, a headlight cone lights the near road, sensor noise
grows; LiDAR gets spurious near-range returns from raindrops, extra range noise and wet dropouts.
The parameters are drawn once per (town, weather) from the seed and written to sensor_config.yaml.
"""

from __future__ import annotations

import numpy as np

WEATHERS = ("ClearNoon", "FoggyNoon", "RainyNight")
AIR_LIGHT = np.array([0.80, 0.81, 0.83])


def degradation_parameters(weather: str, rng: np.random.Generator) -> dict:
    """The seeded parameters of one weather (plain floats, for the YAML record)."""
    if weather == "ClearNoon":
        return {"kind": "none"}
    if weather == "FoggyNoon":
        vis = float(rng.uniform(45.0, 90.0))
        return {"kind": "fog", "visibility_m": vis, "extinction_per_m": 3.912 / vis,
                "lidar_detection_threshold": 0.01, "air_light_rgb": AIR_LIGHT.tolist()}
    if weather == "RainyNight":
        return {"kind": "rain_night", "image_gain": float(rng.uniform(0.10, 0.18)),
                "headlight_gain": float(rng.uniform(0.8, 1.1)), "headlight_range_m": 20.0,
                "image_noise_sigma": float(rng.uniform(0.02, 0.04)),
                "lidar_spurious_fraction": float(rng.uniform(0.004, 0.012)), "lidar_spurious_max_range_m": 12.0,
                "lidar_range_sigma_m": 0.03, "lidar_dropout": float(rng.uniform(0.03, 0.08))}
    raise ValueError(f"unknown weather {weather!r}; known: {', '.join(WEATHERS)}")


def degrade_image(rgb: np.ndarray, depth: np.ndarray, rays_cam: np.ndarray, params: dict,
                  rng: np.random.Generator) -> np.ndarray:
    """Apply a weather to a clear render (float RGB 0..1, depth in m with inf for sky)."""
    kind = params["kind"]
    if kind == "none":
        return rgb
    if kind == "fog":
        t = np.exp(-params["extinction_per_m"] * np.where(np.isfinite(depth), depth, np.inf))[..., None]
        return rgb * t + np.asarray(params["air_light_rgb"]) * (1.0 - t)
    h, w = depth.shape
    forward = rays_cam[:, 2].reshape(h, w)                      # cos of the angle to the optical axis
    below = np.clip(rays_cam[:, 1].reshape(h, w) + 0.15, 0.0, 1.0)  # headlights aim down the road
    d = np.where(np.isfinite(depth), depth, np.inf)
    light = params["headlight_gain"] * forward ** 12 * np.exp(-d / params["headlight_range_m"]) * (0.4 + below)
    sky = ~np.isfinite(depth)
    out = rgb * (params["image_gain"] + light)[..., None]
    out[sky] = np.array([0.03, 0.035, 0.05])
    out = out + rng.normal(0.0, params["image_noise_sigma"], out.shape)
    return np.clip(out, 0.0, 1.0)


def degrade_lidar(ranges: np.ndarray, intensity: np.ndarray, valid: np.ndarray, params: dict,
                  rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-ray (range, intensity, valid) after the weather; order of rays is kept (channel-major)."""
    kind = params["kind"]
    r, inten, ok = ranges.copy(), intensity.copy(), valid.copy()
    if kind == "none":
        return r, inten, ok
    if kind == "fog":
        att = np.exp(-2.0 * params["extinction_per_m"] * np.where(ok, r, 0.0))
        inten = inten * att
        ok &= inten >= params["lidar_detection_threshold"]
        return r, inten, ok
    n = len(r)
    r = np.where(ok, r + rng.normal(0.0, params["lidar_range_sigma_m"], n), r)
    ok &= rng.random(n) >= params["lidar_dropout"]
    drops = rng.random(n) < params["lidar_spurious_fraction"]
    r[drops] = rng.uniform(0.8, params["lidar_spurious_max_range_m"], int(drops.sum()))
    inten[drops] = rng.uniform(0.0, 0.08, int(drops.sum()))
    ok |= drops
    return r, inten, ok
