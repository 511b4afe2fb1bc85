"""IMU windows: 16 samples spanning each frame interval [t_{k-1}, t_k] (DESIGN §3).

Samples are linearly interpolated from the raw IMU stream at 16 evenly spaced instants. A
window is valid only if the raw stream covers it without a gap longer than `max_gap_periods`
nominal sample periods; frame 0 has no interval and is never valid. Invalid windows are
zeros with ``valid=False`` — never padded data presented as real.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from admbench.config.preprocess import ImuParams
from admbench.errors import InputError

#: Default of `max_gap_periods` (`imu.max_gap`, `--imu-max-gap`).
MAX_GAP_PERIODS = ImuParams().max_gap

N_SAMPLES = 16


def parse_timestamps(path: str | Path) -> np.ndarray:
    """KITTI raw `timestamps.txt` ('YYYY-MM-DD HH:MM:SS.fffffffff') -> int64 nanoseconds, full precision.

    Raises InputError naming the line for unparsable or non-increasing stamps.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError("timestamps file not found", path=path)
    try:
        lines = path.read_bytes().decode("ascii").splitlines()
    except UnicodeDecodeError as exc:
        raise InputError(f"not ASCII text (byte {exc.start} is {path.read_bytes()[exc.start]:#04x})",
                         path=path) from None
    out = np.empty(len(lines), dtype=np.int64)
    for i, line in enumerate(lines):
        try:
            out[i] = np.datetime64(line.strip().replace(" ", "T"), "ns").astype(np.int64)
        except ValueError:
            raise InputError(f"cannot parse timestamp {line.strip()!r}", path=path, line=i + 1) from None
    bad = np.flatnonzero(np.diff(out) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise InputError(f"timestamp {lines[i].strip()} is not after the previous one {lines[i - 1].strip()} "
                         "(non-monotonic timestamps)", path=path, line=i + 1)
    return out


def imu_windows(sample_times: np.ndarray, samples: np.ndarray, frame_times: np.ndarray, n: int = N_SAMPLES,
                max_gap_periods: float = MAX_GAP_PERIODS) -> tuple[np.ndarray, np.ndarray, list[str | None]]:
    """(K, n, C) float32 windows, (K,) bool validity and the reason for each invalid window.

    `sample_times` (M,) s increasing, `samples` (M, C), `frame_times` (K,) s increasing.
    """
    t = np.asarray(sample_times, dtype=np.float64)
    x = np.asarray(samples, dtype=np.float64)
    ft = np.asarray(frame_times, dtype=np.float64)
    k_frames = len(ft)
    windows = np.zeros((k_frames, n, x.shape[1]), dtype=np.float32)
    valid = np.zeros(k_frames, dtype=bool)
    reasons: list[str | None] = ["frame 0 has no preceding interval"] + [None] * (k_frames - 1)
    if len(t) < 2:
        return windows, valid, ["fewer than 2 IMU samples"] * k_frames
    period = float(np.median(np.diff(t)))
    for k in range(1, k_frames):
        a, b = ft[k - 1], ft[k]
        if a < t[0] or b > t[-1]:
            reasons[k] = f"IMU samples cover [{t[0]:.3f}, {t[-1]:.3f}] s, not the window [{a:.3f}, {b:.3f}] s"
            continue
        i0 = max(int(np.searchsorted(t, a, side="right")) - 1, 0)
        i1 = min(int(np.searchsorted(t, b, side="left")), len(t) - 1)
        gap = float(np.max(np.diff(t[i0:i1 + 1]))) if i1 > i0 else 0.0
        if gap > max_gap_periods * period:
            reasons[k] = f"IMU gap of {gap:.3f} s (> {max_gap_periods} x {period:.4f} s) in [{a:.3f}, {b:.3f}] s"
            continue
        inst = np.linspace(a, b, n)
        seg_t, seg_x = t[i0:i1 + 1], x[i0:i1 + 1]
        windows[k] = np.stack([np.interp(inst, seg_t, seg_x[:, c]) for c in range(x.shape[1])], axis=1)
        valid[k] = True
    return windows, valid, reasons


def integrate_gyro(window: np.ndarray, dt: float) -> np.ndarray:
    """Rotation (3, 3) accumulated by the gyro samples of one window (trapezoidal, sample spacing dt)."""
    from scipy.spatial.transform import Rotation

    rot = np.eye(3)
    w = np.asarray(window[:, :3], dtype=np.float64)
    for i in range(len(w) - 1):
        rot = rot @ Rotation.from_rotvec(0.5 * (w[i] + w[i + 1]) * dt).as_matrix()
    return rot
