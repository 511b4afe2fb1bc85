"""float32 <-> float16 conversions of whole images, vectorised by OpenCV and bit-identical to numpy's casts.

numpy converts float16 element by element (~2 ns a value either way); the store's LiDAR images are
float16, so every frame pays it twice (writing the image, reading it back for the statistics).
OpenCV's conversions are vectorised. Each is used only after a probe shows it rounds exactly as numpy
does (ties to even, subnormals, overflow, signed zeros, NaN); otherwise numpy's cast is used.
"""

from __future__ import annotations

import functools

import cv2
import numpy as np

_PROBE32 = np.array([0.0, -0.0, 1.0, 1 / 3, -2.5e-3, 1.0 + 2.0 ** -11, 1.0 + 3 * 2.0 ** -11, 6.0e-8, 2.0 ** -25,
                     3.0e-5, 65504.0, 65519.0, 65520.0, 1e9, -1e9, 119.99, -79.5001], dtype=np.float32)


def _cv_ok(arr: np.ndarray) -> bool:
    """OpenCV takes a C-contiguous array of >= 2 dimensions as rows x columns (one channel); a row of
    fewer than 8 values it may read as a scalar, so small arrays keep numpy's cast (their cost is nil)."""
    return arr.ndim >= 2 and arr.flags.c_contiguous and arr.shape[-1] >= 8


def to_float16(src: np.ndarray, out: np.ndarray) -> None:
    """out[...] = src (float32) rounded to float16, as ``src.astype(np.float16)`` but vectorised."""
    if _opencv_float16_exact() and _cv_ok(src) and out.flags.c_contiguous:
        width = src.shape[-1]
        flat_out = out.reshape(-1, width)
        got = cv2.multiply(np.asarray(src, dtype=np.float32).reshape(-1, width), 1.0, dtype=cv2.CV_16F,
                           dst=flat_out)
        if not np.shares_memory(got, out):
            flat_out[...] = got
        return
    out[...] = src


def to_float32(src: np.ndarray) -> np.ndarray:
    """``src.astype(np.float32)``; a float16 array is widened by OpenCV (exact: every float16 is a float32)."""
    if src.dtype == np.float16 and _cv_ok(src) and _opencv_widens_exactly():
        width = src.shape[-1]
        return cv2.multiply(src.reshape(-1, width), 1.0, dtype=cv2.CV_32F).reshape(src.shape)
    return src.astype(np.float32)


def nonzero_float16(src: np.ndarray) -> np.ndarray:
    """``src != 0`` for float16 (-0.0 counts as zero, NaN as non-zero), on the bits: numpy's float16 compare is
    scalar."""
    return (src.view(np.uint16) & np.uint16(0x7FFF)) != 0


@functools.cache
def _opencv_float16_exact() -> bool:
    """Whether this OpenCV converts float32 -> float16 exactly as numpy (ties to even, subnormals, overflow)."""
    try:
        got = cv2.multiply(_PROBE32.reshape(1, -1), 1.0, dtype=cv2.CV_16F)
    except cv2.error:
        return False
    with np.errstate(over="ignore"):
        want = _PROBE32.astype(np.float16)
    return got.dtype == np.float16 and got.shape == (1, _PROBE32.size) and \
        np.array_equal(got.ravel().view(np.uint16), want.view(np.uint16))


@functools.cache
def _opencv_widens_exactly() -> bool:
    """Whether this OpenCV widens every float16 bit pattern (NaN payloads aside) to numpy's float32."""
    every = np.arange(1 << 16, dtype=np.uint32).astype(np.uint16).view(np.float16).reshape(256, 256)
    try:
        got = cv2.multiply(every, 1.0, dtype=cv2.CV_32F)
    except cv2.error:
        return False
    want = every.astype(np.float32)
    nan = np.isnan(want)
    return got.dtype == np.float32 and got.shape == want.shape and bool(np.all(np.isnan(got[nan]))) and \
        np.array_equal(got[~nan].view(np.uint32), want[~nan].view(np.uint32))
