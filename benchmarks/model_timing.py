"""What the model benchmarks share: random input windows, the frames a stream is fed, and the timer.

`bench_model` (demo-size training and inference) and `paper_inference` (paper-size inference, one process per
model) both time the model on these, so they agree on what a window and a streamed frame are.
"""

from __future__ import annotations

import statistics
import time

import torch


def window_batch(sensors, b, t, device, sizes):
    """A random batch of ``b`` windows of ``t`` steps for ``sensors``, frames of ``sizes`` (sensor -> C, H, W)."""
    batch = {s: torch.randn(b, t + 1, *sizes[s], device=device) for s in sensors if s != "imu"}
    if "imu" in sensors:
        batch["imu"] = torch.randn(b, t, 16, 6, device=device)
    batch["valid"] = {s: torch.ones(b, t, dtype=torch.bool, device=device) for s in sensors}
    return batch


def timed(fn, reps, device, warmup=2):
    """Median seconds per call (robust to other processes on a shared machine), after ``warmup`` calls."""
    for _ in range(warmup):  # first calls pay for allocator and kernel set-up
        fn()
    times = []
    for _ in range(reps):
        if device == "cuda":
            torch.cuda.synchronize()
        start = time.perf_counter()
        fn()
        if device == "cuda":
            torch.cuda.synchronize()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def stream_frames(batch, sensors, t):
    """(the T + 1 frames of ``batch`` that fill a stream's cache, the frame then pushed again and again).

    Frame k carries the IMU window ending at it (step k - 1); sets without an IMU (LO, VO) carry none."""
    def frame(k):
        imu = {"imu": batch["imu"][:, max(k - 1, 0)]} if "imu" in sensors else {}
        return {**{s: batch[s][:, k] for s in sensors if s != "imu"}, **imu}

    return [frame(k) for k in range(t + 1)], frame(t)
