"""Seeded camera degradations for CARLA-Loc's weathers (ClearNoon, FoggyNoon, RainyNight).

As in real CARLA renders, weather changes the cameras only: CARLA's ray-cast LiDAR ignores fog and
rain, so CARLA-Loc holds one LiDAR recording per town and dynamics, shared by every weather.
FoggyNoon: Koschmieder extinction alpha = 3.912 / visibility, I = I0 t + A (1 - t) with
t = exp(-alpha d) (contrast falls with depth towards the air light A). RainyNight: camera gain drops
to night level, a headlight cone lights the near road, rain streaks cross the image and sensor noise
grows. The parameters are drawn once per (town, weather) from the seed and written to sensor_config.yaml.
"""

from __future__ import annotations

import numpy as np

from admbench.config.preprocess import WEATHERS

AIR_LIGHT = np.array([0.80, 0.81, 0.83])


def degradation_parameters(weather: str, rng: np.random.Generator) -> dict:
    """The seeded parameters of one weather (plain floats, for the YAML record)."""
    if weather == "ClearNoon":
        return {"kind": "none"}
    if weather == "FoggyNoon":
        vis = float(rng.uniform(45.0, 90.0))
        return {"kind": "fog", "visibility_m": vis, "extinction_per_m": 3.912 / vis,
                "air_light_rgb": AIR_LIGHT.tolist()}
    if weather == "RainyNight":
        return {"kind": "rain_night", "image_gain": float(rng.uniform(0.10, 0.18)),
                "headlight_gain": float(rng.uniform(0.8, 1.1)), "headlight_range_m": 20.0,
                "image_noise_sigma": float(rng.uniform(0.02, 0.04)),
                "rain_streak_density": float(rng.uniform(0.002, 0.004)), "rain_streak_length_px": 0.06}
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
    out = _rain_streaks(out, params, rng)
    out = out + rng.normal(0.0, params["image_noise_sigma"], out.shape)
    return np.clip(out, 0.0, 1.0)


def _rain_streaks(rgb: np.ndarray, params: dict, rng: np.random.Generator) -> np.ndarray:
    """Short, slightly slanted bright streaks (drops lit by the headlights), a new draw every frame."""
    h, w = rgb.shape[:2]
    n = rng.poisson(params["rain_streak_density"] * h * w)
    length = max(2, int(round(params["rain_streak_length_px"] * h)))
    out = rgb.copy()
    y0, x0 = rng.integers(0, h, n), rng.integers(0, w, n)
    for step in range(length):
        y, x = np.clip(y0 + step, 0, h - 1), np.clip(x0 + step // 3, 0, w - 1)
        out[y, x] = np.maximum(out[y, x], 0.35)
    return out
