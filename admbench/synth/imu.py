"""IMU measurements from the trajectory: true specific force and rate + bias random walk + white noise."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from admbench.synth.trajectory import Trajectory


@dataclass(frozen=True)
class ImuNoise:
    """Per-sample white noise, bias random walk (per sqrt(s)) and initial bias spread; automotive MEMS grade."""

    acc_sigma: float = 0.02         # m/s^2 per sample at 100 Hz
    gyro_sigma: float = 5e-4        # rad/s per sample
    acc_bias_sigma: float = 0.02    # m/s^2, initial bias (per axis)
    gyro_bias_sigma: float = 2e-4   # rad/s
    acc_bias_walk: float = 2e-4     # m/s^2 / sqrt(s)
    gyro_bias_walk: float = 2e-5    # rad/s / sqrt(s)

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class ImuSamples:
    time: np.ndarray       # (N,)
    acc: np.ndarray        # (N, 3) measured specific force, body frame
    gyro: np.ndarray       # (N, 3) measured angular rate, body frame
    acc_bias: np.ndarray   # (N, 3) the bias inside acc
    gyro_bias: np.ndarray  # (N, 3)


def measure(traj: Trajectory, times: np.ndarray, rng: np.random.Generator, noise: ImuNoise = ImuNoise()) -> ImuSamples:
    """Sample an IMU rigidly at the body origin at ``times`` (uniform rate expected)."""
    n = len(times)
    dt = float(np.median(np.diff(times))) if n > 1 else 0.01

    def bias(sigma0, walk):
        return rng.normal(0, sigma0, 3) + np.cumsum(rng.normal(0, walk * np.sqrt(dt), (n, 3)), axis=0)

    ba, bg = bias(noise.acc_bias_sigma, noise.acc_bias_walk), bias(noise.gyro_bias_sigma, noise.gyro_bias_walk)
    acc = traj.specific_force_body(times) + ba + rng.normal(0, noise.acc_sigma, (n, 3))
    gyro = traj.angular_velocity_body(times) + bg + rng.normal(0, noise.gyro_sigma, (n, 3))
    return ImuSamples(times, acc, gyro, ba, bg)
