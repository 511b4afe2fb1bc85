"""Settings a process makes before preprocessing frames: one OpenCV thread, and an allocator that keeps
large blocks.

A frame's transforms allocate and free dozens of arrays of 0.2-2 MB (a 124 k-point scan is 2 MB of
float32). glibc serves blocks above its mmap threshold (128 kB until the first such block is freed,
fixed at 128 kB where ``MALLOC_TRIM_THRESHOLD_`` is set, as Dask's nanny does for its workers) with a
fresh mapping each time, so every temporary costs page faults: a scan's projection + normals takes
about 20 ms of CPU in a Dask worker against 7 ms with large blocks kept (bench_preprocess.py
--dask-allocator). Raising the mmap and trim thresholds keeps them in the heap for reuse. The bytes written do not
depend on it.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
MMAP_THRESHOLD = 32 << 20   #: glibc's own upper bound for its dynamic threshold (DEFAULT_MMAP_THRESHOLD_MAX)
TRIM_THRESHOLD = 2 * MMAP_THRESHOLD   #: freed heap kept before returning memory to the OS


@functools.cache
def keep_large_blocks() -> bool:
    """Raise glibc's mmap and trim thresholds in this process (once: finding libc runs ldconfig); False where
    the C library is not glibc."""
    name = ctypes.util.find_library("c")
    if not name:
        return False
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError):   # not glibc (musl, macOS, Windows)
        return False
    return bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD))


def frame_worker() -> None:
    """Set up a process that runs frame blocks: one OpenCV thread (N processes use N cores), large blocks kept."""
    import cv2

    cv2.setNumThreads(1)
    keep_large_blocks()
