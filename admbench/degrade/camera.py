"""Camera faults on the stored images (F, 3, h, w), intensities 0..255, before normalisation.

Window operations ``(x, level, rng) -> x`` (training's ``rgb=KIND``, ``predict --degrade``) draw from the
window's generator; condition operations ``(raw, frames, level, ctx, name) -> raw`` (the benchmark's
``camera-*``) draw per frame from the `SequenceContext`. ``dark`` is both: ``rgb=dark`` and ``camera-dark``.
"""

from __future__ import annotations

import cv2
import numpy as np

from admbench.degrade.context import SequenceContext


def dark(x: np.ndarray, factor: float, rng: np.random.Generator | None = None) -> np.ndarray:
    """Under-exposure: every intensity times ``factor`` (draws nothing)."""
    return (np.asarray(x, np.float32) * np.float32(factor)).astype(np.float32)


def noise(x: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Gaussian sensor noise of ``sigma`` (0..255 units), clipped to the valid range."""
    return np.clip(x + rng.normal(0.0, sigma, x.shape).astype(np.float32), 0.0, 255.0)


def freeze(x: np.ndarray, level: None = None, rng: np.random.Generator | None = None) -> np.ndarray:
    """A stuck driver: every frame of the window is its first."""
    return np.broadcast_to(x[:1], x.shape).copy()


def black(x: np.ndarray, level: None = None, rng: np.random.Generator | None = None) -> np.ndarray:
    """Every frame of the window all black (fed, not masked)."""
    return np.zeros_like(x)


def black_frames(raw: np.ndarray, frames: np.ndarray, fraction: float, ctx: SequenceContext,
                 name: str) -> np.ndarray:
    """A dropping driver: each frame is delivered all black with probability ``fraction`` (fed, not masked)."""
    out = np.asarray(raw, np.float32).copy()
    for i, f in enumerate(frames):
        if ctx.rng(name, int(f)).random() < fraction:
            out[i] = 0.0
    return out


def missing_frames(n_frames: int, fraction: float, ctx: SequenceContext, name: str) -> np.ndarray:
    """Bool per frame: no image at all (the driver reports none) with probability ``fraction``, drawn per frame;
    the model gets the camera masked (invalid) there, as for a frame the store marks invalid."""
    return np.array([ctx.rng(name, f).random() < fraction for f in range(n_frames)], dtype=bool)


def blur_length(width: int, fraction: float) -> int:
    """Kernel length in pixels of a blur spanning ``fraction`` of the image width (at least 2)."""
    return max(2, int(round(fraction * width)))


def motion_blur(raw: np.ndarray, frames: np.ndarray, fraction: float, ctx: SequenceContext,
                name: str) -> np.ndarray:
    """Horizontal motion blur (a box kernel along the rows) spanning ``fraction`` of the image width."""
    x = np.asarray(raw, np.float32)
    k = blur_length(x.shape[-1], fraction)
    out = np.empty_like(x)
    for i in range(len(x)):
        hwc = np.ascontiguousarray(x[i].transpose(1, 2, 0))
        out[i] = cv2.blur(hwc, (k, 1), borderType=cv2.BORDER_REFLECT).reshape(hwc.shape).transpose(2, 0, 1)
    return out
