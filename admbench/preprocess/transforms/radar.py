"""Radar detections -> bird's-eye-view grid with a Doppler channel (DESIGN §3 ``radar_bev``).

Input detections are (velocity, azimuth, altitude, depth) rows in CARLA's order, already in the
right-handed sensor frame (x forward, y left, z up; azimuth positive to the left). They are placed at
x = d·cos(alt)·cos(az), y = d·cos(alt)·sin(az), z = d·sin(alt) and binned with one `np.bincount` per
channel:

- ch0 density: ``log1p(count)`` per cell by default (``density="count"`` keeps the raw count); the log
  keeps a ground patch with dozens of returns and a lone far return within one order of magnitude.
- ch1 mean height z of the cell's detections (m).
- ch2 mean Doppler (radial) velocity of the cell's detections (m/s, positive = receding, CARLA's sign).

Empty cells are 0 in every channel. Row i covers x in [x_min + i·res, x_min + (i+1)·res), column j
covers y in [y_min + j·res, ...); detections outside the grid are dropped.

The grid's extent and cell size are `RadarGrid` (`admbench.config.preprocess`, with the defaults and why).
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

import numpy as np

from admbench.config.preprocess import RadarGrid
from admbench.errors import ConfigError
from admbench.preprocess.transforms import OutputSpec, SensorTransform, register_transform
from admbench.store.schema import SENSOR_DATA

#: The grid's parameters (store `params.radar`), declared in `admbench.config.preprocess`.
RadarBEVParams = RadarGrid
#: The default grid (frozen, so one shared instance is safe as a default argument).
DEFAULT_BEV_PARAMS = RadarBEVParams()


def radar_to_xyz(detections: np.ndarray) -> np.ndarray:
    """(M, 4) (velocity, azimuth, altitude, depth) -> (M, 3) Cartesian points in the radar frame."""
    az, alt, depth = (detections[:, i].astype(np.float64) for i in (1, 2, 3))
    horiz = depth * np.cos(alt)
    return np.stack([horiz * np.cos(az), horiz * np.sin(az), depth * np.sin(alt)], axis=1)


def radar_bev(detections: np.ndarray, params: RadarBEVParams = DEFAULT_BEV_PARAMS) -> np.ndarray:
    """Bin (M, 4) radar detections into a (3, Hb, Wb) float16 BEV grid (see the module docstring)."""
    detections = np.asarray(detections)
    if detections.ndim != 2 or detections.shape[1] != 4:
        raise ValueError("radar detections must be (M, 4) (velocity, azimuth, altitude, depth), "
                         f"got {detections.shape}")
    hb, wb = params.shape
    out = np.zeros((3, hb, wb), dtype=np.float16)
    if len(detections) == 0:
        return out
    xyz = radar_to_xyz(detections)
    finite = np.isfinite(xyz).all(axis=1) & np.isfinite(detections[:, 0])
    row = np.floor((xyz[:, 0] - params.x_min) / params.resolution)
    col = np.floor((xyz[:, 1] - params.y_min) / params.resolution)
    keep = finite & (row >= 0) & (row < hb) & (col >= 0) & (col < wb)
    if not keep.any():
        return out
    cell = row[keep].astype(np.int64) * wb + col[keep].astype(np.int64)
    n = hb * wb
    count = np.bincount(cell, minlength=n).astype(np.float64)
    occupied = count > 0
    height = np.bincount(cell, weights=xyz[keep, 2], minlength=n)
    doppler = np.bincount(cell, weights=detections[keep, 0].astype(np.float64), minlength=n)
    height[occupied] /= count[occupied]
    doppler[occupied] /= count[occupied]
    density = np.log1p(count) if params.density == "log1p" else count
    out[0] = density.reshape(hb, wb)
    out[1] = height.reshape(hb, wb)
    out[2] = doppler.reshape(hb, wb)
    return out


def _apply(detections: np.ndarray, params: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    p = RadarBEVParams(**{k: params[k] for k in DEFAULTS})
    bev = radar_bev(detections, p)
    return {"radar_bev": bev}, {"detections": len(detections), "occupied_cells": int((bev[0] > 0).sum())}


def _validate(params: dict[str, Any]) -> None:
    try:
        RadarBEVParams(**params)
    except TypeError as exc:
        raise ConfigError(str(exc)) from None


def _shape(params: dict[str, Any]) -> tuple[int, int, int]:
    return (3, *RadarBEVParams(**{k: params[k] for k in DEFAULTS}).shape)


#: Transform parameters (store `params.radar`) = the RadarBEVParams fields.
DEFAULTS: dict[str, Any] = {k: v for k, v in asdict(RadarBEVParams()).items()}

register_transform(SensorTransform(
    stream="radar", field="radar", apply=_apply, defaults=DEFAULTS, validate=_validate,
    outputs=(OutputSpec("radar_bev", _shape, SENSOR_DATA["radar"].dtype, image=True,
                        stats_mask=lambda bev: bev[0] > 0),)))  # statistics over occupied cells
