"""IMU faults on the stored windows (steps, 16, 6): [ω_x, ω_y, ω_z, a_x, a_y, a_z] in the IMU frame.

Window operations ``(x, level, rng) -> x`` (training's ``imu=KIND``, ``predict --degrade``) act on every sample
of the window, all six axes alike, drawing from the window's generator.

Condition operations ``(raw, steps, level, ctx, name) -> raw`` (the benchmark's ``imu-*``): ``steps`` are
sequence step indices (step k ends at frame k); levels are (gyro, accelerometer) pairs where the two differ.
Invalid windows (all zero, ``imu_valid`` False) stay zero: they are masked by the model, and a condition must
not turn them into data.
"""

from __future__ import annotations

import numpy as np

from admbench.degrade.context import SequenceContext
from admbench.degrade.lidar import mount_error


def noise_all_axes(x: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """White noise of one ``sigma`` (the sensor's units) on every sample and axis (``imu=noise``)."""
    return x + rng.normal(0.0, sigma, x.shape).astype(np.float32)


def bias_all_axes(x: np.ndarray, offset: float, rng: np.random.Generator | None = None) -> np.ndarray:
    """A constant ``offset`` added to all six axes of every sample (``imu=bias``; draws nothing)."""
    return x + np.float32(offset)


def _live(x: np.ndarray) -> np.ndarray:
    return (x != 0).any(axis=(1, 2))


def white_noise(raw: np.ndarray, steps: np.ndarray, sigma: tuple[float, float], ctx: SequenceContext,
                name: str) -> np.ndarray:
    """Gaussian noise, ``sigma`` = (gyro rad/s, accelerometer m/s²), drawn per step."""
    x = np.asarray(raw, np.float32).copy()
    scale = np.array([sigma[0]] * 3 + [sigma[1]] * 3, np.float32)
    for i, k in enumerate(steps):
        if _live(x[i:i + 1])[0]:
            x[i] += ctx.rng(name, int(k)).normal(0.0, 1.0, x[i].shape).astype(np.float32) * scale
    return x


def sequence_bias(ctx: SequenceContext, name: str, magnitude: tuple[float, float]) -> np.ndarray:
    """(6,) constant bias of the sequence: a random direction per sensor triad, of the given norms."""
    rng = ctx.rng(name, "bias")
    g, a = rng.normal(size=3), rng.normal(size=3)
    return np.concatenate([g / np.linalg.norm(g) * magnitude[0], a / np.linalg.norm(a) * magnitude[1]])


def bias_direction(raw: np.ndarray, steps: np.ndarray, magnitude: tuple[float, float], ctx: SequenceContext,
                   name: str) -> np.ndarray:
    """A constant bias of the given (gyro rad/s, accelerometer m/s²) norms, in the direction `sequence_bias`
    draws once per sequence, on every valid sample of the sequence (``imu=bias_direction``, ``imu-bias``)."""
    x = np.asarray(raw, np.float32).copy()
    live = _live(x)
    x[live] += sequence_bias(ctx, name, magnitude).astype(np.float32)
    return x


def misaligned(raw: np.ndarray, steps: np.ndarray, degrees: float, ctx: SequenceContext, name: str) -> np.ndarray:
    """The IMU mounted ``degrees`` off its calibrated extrinsic: gyro and accelerometer vectors rotated."""
    rot = mount_error(ctx, name, "imu", degrees).astype(np.float32)
    x = np.asarray(raw, np.float32).copy()
    x[..., :3] = x[..., :3] @ rot.T
    x[..., 3:] = x[..., 3:] @ rot.T
    return x


def _series(ctx: SequenceContext) -> tuple[np.ndarray, np.ndarray]:
    """The sequence's valid IMU samples as one time series (times, (M, 6)), shared endpoints kept once."""
    imu, valid, t = ctx.imu(), ctx.imu_valid().astype(bool), ctx.times
    times, values = [], []
    for k in range(1, len(imu)):
        if not valid[k]:
            continue
        inst = np.linspace(t[k - 1], t[k], imu.shape[1])
        keep = slice(1, None) if times and np.isclose(times[-1][-1], inst[0]) else slice(None)
        times.append(inst[keep])
        values.append(imu[k][keep])
    if not times:
        return np.zeros(0), np.zeros((0, imu.shape[2]))
    return np.concatenate(times), np.concatenate(values).astype(np.float64)


def clock_offset(raw: np.ndarray, steps: np.ndarray, offset_s: float, ctx: SequenceContext,
                 name: str) -> np.ndarray:
    """The IMU clock ``offset_s`` seconds late: each window holds the samples taken ``offset_s`` later,
    interpolated from the whole sequence's stream (held at its ends)."""
    if ctx.imu is None or ctx.times is None:
        return np.asarray(raw, np.float32)
    times, values = _series(ctx)
    x = np.asarray(raw, np.float32).copy()
    if len(times) < 2:
        return x
    valid = ctx.imu_valid().astype(bool)
    for i, k in enumerate(steps):
        k = int(k)
        if k < 1 or not valid[k]:
            continue
        inst = np.linspace(ctx.times[k - 1], ctx.times[k], x.shape[1]) + offset_s
        for c in range(x.shape[2]):
            x[i, :, c] = np.interp(inst, times, values[:, c])
    return x
