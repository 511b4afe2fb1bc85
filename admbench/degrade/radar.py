"""Radar faults on the stored BEV images (F, C, H, W): density, height, Doppler channels."""

from __future__ import annotations

import numpy as np


def clutter(x: np.ndarray, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """A fraction of the BEV cells (the same on every channel) lit with random returns (``radar=clutter``)."""
    lit = rng.random((x.shape[0], 1) + x.shape[2:]) < fraction
    returns = np.concatenate([rng.uniform(0.5, 3.0, x[:, :1].shape), rng.normal(0.0, 1.0, x[:, 1:].shape)], axis=1)
    return np.where(lit, returns, x).astype(np.float32)
