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

Defaults fit CARLA's default radar (30°×30° field of view, 100 m range): x 0..100 m forward,
y −32..32 m (100 m·tan 15° = 26.8 m plus margin), 1 m cells -> a (3, 100, 64) grid.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from admbench.errors import ConfigError
from admbench.preprocess.transforms import OutputSpec, SensorTransform, register_transform
from admbench.store.schema import SENSOR_DATA


@dataclass(frozen=True)
class RadarBEVParams:
    """Grid extent (m) and cell size (m) of the radar BEV; recorded in the store."""

    x_min: float = 0.0
    x_max: float = 100.0
    y_min: float = -32.0
    y_max: float = 32.0
    resolution: float = 1.0
    density: str = "log1p"  #: "log1p" or "count"

    def __post_init__(self) -> None:
        if not (self.x_max > self.x_min and self.y_max > self.y_min and self.resolution > 0):
            raise ValueError(f"empty radar BEV grid: {self}")
        if self.density not in ("log1p", "count"):
            raise ValueError(f"radar BEV density must be 'log1p' or 'count', not {self.density!r}")

    @property
    def shape(self) -> tuple[int, int]:
        """(Hb, Wb): rows along x, columns along y."""
        return (int(round((self.x_max - self.x_min) / self.resolution)),
                int(round((self.y_max - self.y_min) / self.resolution)))

    def as_attrs(self) -> dict[str, Any]:
        return {**asdict(self), "shape": list(self.shape),
                "channels": ["density", "mean_height_m", "mean_doppler_mps"],
                "axes": "row = x forward from x_min, column = y left from y_min"}


def radar_to_xyz(detections: np.ndarray) -> np.ndarray:
    """(M, 4) (velocity, azimuth, altitude, depth) -> (M, 3) Cartesian points in the radar frame."""
    az, alt, depth = (detections[:, i].astype(np.float64) for i in (1, 2, 3))
    horiz = depth * np.cos(alt)
    return np.stack([horiz * np.cos(az), horiz * np.sin(az), depth * np.sin(alt)], axis=1)


def radar_bev(detections: np.ndarray, params: RadarBEVParams = RadarBEVParams()) -> np.ndarray:
    """Bin (M, 4) radar detections into a (3, Hb, Wb) float16 BEV grid (see the module docstring)."""
    detections = np.asarray(detections)
    if detections.ndim != 2 or detections.shape[1] != 4:
        raise ValueError(f"radar detections must be (M, 4) (velocity, azimuth, altitude, depth), got {detections.shape}")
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
    unknown = sorted(set(params) - set(DEFAULTS))
    if unknown:
        raise ConfigError(f"unknown radar BEV parameter(s) {', '.join(unknown)}; known: {', '.join(DEFAULTS)}")
    try:
        RadarBEVParams(**params)
    except (TypeError, ValueError) as exc:
        raise ConfigError(str(exc)) from None


def _shape(params: dict[str, Any]) -> tuple[int, int, int]:
    return (3, *RadarBEVParams(**{k: params[k] for k in DEFAULTS}).shape)


#: Transform parameters (store `params.radar`) = the RadarBEVParams fields.
DEFAULTS: dict[str, Any] = {k: v for k, v in asdict(RadarBEVParams()).items()}

register_transform(SensorTransform(
    stream="radar", field="radar", apply=_apply, defaults=DEFAULTS, validate=_validate,
    outputs=(OutputSpec("radar_bev", _shape, SENSOR_DATA["radar"].dtype, image=True,
                        stats_mask=lambda bev: bev[0] > 0),)))  # statistics over occupied cells
