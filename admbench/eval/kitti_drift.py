"""KITTI odometry drift (t_rel, r_rel) with the official devkit protocol, vectorised in numpy.

The devkit (`evaluate_odometry.cpp`) cuts the ground-truth path into segments: from every
`step`-th frame, for each length L in 100..800 m, up to the first frame whose cumulative path
distance exceeds the start's by more than L (strict >). The error of the segment is
E = inv(dRES) dGT; t_err = |t(E)| / L, r_err = acos(clamp((tr R(E) - 1) / 2)) / L. Results are
plain means over segments, pooled over sequences. evo has no such metric, hence this module.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

LENGTHS_M: tuple[float, ...] = (100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0)
STEP_FRAMES = 10
FRAME_PERIOD_S = 0.1
SPEED_BINS_MPS: tuple[float, ...] = tuple(float(s) for s in range(2, 26, 2))
LENGTH_BIN_HALF_WIDTH_M = 1.0
SPEED_BIN_HALF_WIDTH_MPS = 2.0
MIN_BIN_COUNT = 3


@dataclass(frozen=True)
class DriftSegments:
    """All evaluated segments of one or more sequences (one entry per segment)."""

    first: np.ndarray          # first frame index
    last: np.ndarray           # last frame index
    length_m: np.ndarray       # nominal segment length L
    t_err: np.ndarray          # translation error per metre (m/m)
    r_err: np.ndarray          # rotation error per metre (rad/m)
    speed_mps: np.ndarray      # L / (frame_period * (last - first + 1)), the devkit's speed
    params: dict = field(default_factory=dict)

    @property
    def count(self) -> int:
        return int(self.t_err.size)

    @property
    def t_rel_percent(self) -> float:
        """Mean translation drift in % (NaN when no segment fits)."""
        return float(100.0 * self.t_err.mean()) if self.count else float("nan")

    @property
    def r_rel_deg_per_100m(self) -> float:
        """Mean rotation drift in deg/100 m (NaN when no segment fits)."""
        return float(100.0 * np.degrees(self.r_err.mean())) if self.count else float("nan")

    def by_length(self) -> list[dict]:
        """The devkit's per-length curve: segments with |len - L| < 1 m, bins with >= 3 segments."""
        return _bins(self.length_m, self.t_err, self.r_err, self.params.get("lengths_m", LENGTHS_M),
                     LENGTH_BIN_HALF_WIDTH_M, "length_m")

    def by_speed(self) -> list[dict]:
        """The devkit's per-speed curve: segments with |speed - s| < 2 m/s for s = 2..24, bins with >= 3."""
        return _bins(self.speed_mps, self.t_err, self.r_err, SPEED_BINS_MPS, SPEED_BIN_HALF_WIDTH_MPS, "speed_mps")


def _bins(key: np.ndarray, t_err: np.ndarray, r_err: np.ndarray, centres, half_width: float, name: str) -> list[dict]:
    centres = np.asarray(centres, dtype=np.float64)
    inside = np.abs(key[None, :] - centres[:, None]) < half_width          # (bins, segments)
    counts = inside.sum(axis=1)
    out = []
    for centre, mask, n in zip(centres, inside, counts):
        if n >= MIN_BIN_COUNT:
            out.append({name: float(centre), "segments": int(n),
                        "t_rel_percent": float(100.0 * t_err[mask].mean()),
                        "r_rel_deg_per_100m": float(100.0 * np.degrees(r_err[mask].mean()))})
    return out


def protocol_params(lengths_m=LENGTHS_M, step_frames: int = STEP_FRAMES,
                    frame_period_s: float = FRAME_PERIOD_S) -> dict:
    """Every parameter of the protocol, for the results file."""
    return {"protocol": "KITTI odometry devkit (evaluate_odometry.cpp)",
            "lengths_m": [float(x) for x in lengths_m], "step_frames": int(step_frames),
            "frame_period_s": float(frame_period_s), "segment_end": "first frame with dist > dist[first] + L",
            "error": "E = inv(dRES) @ dGT; t_err = |t(E)|/L; r_err = acos(clamp((tr R(E)-1)/2))/L",
            "mean": "plain mean over segments, pooled over sequences",
            "length_bin_half_width_m": LENGTH_BIN_HALF_WIDTH_M, "speed_bins_mps": list(SPEED_BINS_MPS),
            "speed_bin_half_width_mps": SPEED_BIN_HALF_WIDTH_MPS, "min_bin_count": MIN_BIN_COUNT}


def path_distances(gt: np.ndarray) -> np.ndarray:
    """Cumulative ground-truth path length (N,), dist[0] = 0, accumulated in float32 like the devkit.

    The devkit's `trajectoryDistances` sums in float; over kilometres that moves a few segment ends by
    one frame, enough to shift the per-length means by ~3e-4 relative. Matching it keeps the
    segments identical to the official ones.
    """
    diff = (gt[:-1, :3, 3] - gt[1:, :3, 3]).astype(np.float32)
    steps = np.sqrt((diff[:, 0] * diff[:, 0] + diff[:, 1] * diff[:, 1]) + diff[:, 2] * diff[:, 2])
    return np.concatenate([np.zeros(1, np.float32), np.cumsum(steps, dtype=np.float32)])


def kitti_drift(gt: np.ndarray, pred: np.ndarray, lengths_m=LENGTHS_M, step_frames: int = STEP_FRAMES,
                frame_period_s: float = FRAME_PERIOD_S) -> DriftSegments:
    """Segments of one sequence; `gt` and `pred` are (N, 4, 4) with the same N.

    A sequence shorter than the shortest length gives zero segments (count 0, NaN means), not an error.
    """
    gt = np.asarray(gt, dtype=np.float64)
    pred = np.asarray(pred, dtype=np.float64)
    if gt.shape != pred.shape or gt.ndim != 3 or gt.shape[1:] != (4, 4):
        raise ValueError(f"ground truth {gt.shape} and prediction {pred.shape} must both be (N, 4, 4)")
    dist = path_distances(gt)
    firsts = np.arange(0, len(gt), step_frames)
    lengths = np.asarray(lengths_m, dtype=np.float64)
    # (starts, lengths): first index whose distance exceeds dist[first] + L (strict >), i.e. searchsorted right.
    targets = dist[firsts][:, None] + lengths.astype(np.float32)[None, :]          # float32, as the devkit
    lasts = np.searchsorted(dist, targets, side="right")
    first_idx, length_idx = np.nonzero(lasts < len(gt))
    first = firsts[first_idx]
    last = lasts[first_idx, length_idx]
    length = lengths[length_idx]
    # General matrix inverses, as the devkit's Matrix::inv: estimates are orthonormal only to ~1e-7, and
    # the rigid inverse [R^T | -R^T t] of such a pose shifts r_rel by ~1e-3 relative against the devkit.
    inv = np.linalg.inv
    d_gt = inv(gt[first]) @ gt[last]
    d_res = inv(pred[first]) @ pred[last]
    err = inv(d_res) @ d_gt
    cos = np.clip(0.5 * (np.trace(err[:, :3, :3], axis1=1, axis2=2) - 1.0), -1.0, 1.0)
    return DriftSegments(first=first, last=last, length_m=length,
                         t_err=np.linalg.norm(err[:, :3, 3], axis=1) / length,
                         r_err=np.arccos(cos) / length,
                         speed_mps=length / (frame_period_s * (last - first + 1)),
                         params=protocol_params(lengths_m, step_frames, frame_period_s))


def pool(segments: list[DriftSegments]) -> DriftSegments:
    """Several sequences as one: their segments concatenated (the devkit's multi-sequence mean)."""
    if not segments:
        empty = np.zeros(0)
        return DriftSegments(empty.astype(int), empty.astype(int), empty, empty, empty, empty, protocol_params())
    cat = lambda name: np.concatenate([getattr(s, name) for s in segments])  # noqa: E731
    return DriftSegments(cat("first"), cat("last"), cat("length_m"), cat("t_err"), cat("r_err"), cat("speed_mps"),
                         segments[0].params)
