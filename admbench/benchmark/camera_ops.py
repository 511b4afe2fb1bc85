"""Camera degradations on the stored images (F, 3, h, w), intensities 0..255, applied frame by frame."""

from __future__ import annotations

import cv2
import numpy as np

from admbench.benchmark.context import SequenceContext


def dark(raw: np.ndarray, frames: np.ndarray, factor: float, ctx: SequenceContext, name: str) -> np.ndarray:
    """Under-exposure: every intensity times ``factor``."""
    return (np.asarray(raw, np.float32) * np.float32(factor)).astype(np.float32)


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
