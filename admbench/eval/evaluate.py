"""`evaluate()`: every metric of every sequence, plus the pooled results, as one `EvalResult`.

This is the library entry point (the CLI, prediction and training validation all call it). Inputs
are pose arrays (N, 4, 4) or `Trajectory` objects by sequence name; poses are paired by timestamp
when both sides have them (as `evo_ape tum`), else frame by frame with equal lengths (`association`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from admbench.errors import InputError
from admbench.eval import pose_errors
from admbench.eval.association import DEFAULT_MAX_DIFF_S, match
from admbench.eval.kitti_drift import DriftSegments, kitti_drift, pool, protocol_params
from admbench.eval.metrics import METRICS, finite_mean, pooled_value
from admbench.eval.trajectory_io import Trajectory
from admbench.json_io import finite_json

RESULTS_FORMAT = 1


@dataclass
class SequenceResult:
    """Metrics of one sequence."""

    name: str
    n_poses: int             # paired poses the metrics use
    ate_raw: dict
    ate_aligned: dict | None
    rpe: dict
    drift: DriftSegments
    matched_by: str = "index"
    unmatched_pred: int = 0
    unmatched_gt: int = 0


@dataclass
class EvalResult:
    """Per-sequence metrics, the pooled KITTI drift over all segments, and every protocol parameter."""

    sequences: dict[str, SequenceResult]
    pooled_drift: DriftSegments
    params: dict = field(default_factory=dict)

    def mean_over_sequences(self, getter) -> float:
        """Plain mean of a per-sequence value, NaN skipped (the paper's 'Avg.' columns)."""
        return finite_mean(getter(s) for s in self.sequences.values())

    def to_dict(self) -> dict:
        """JSON-ready results with units; NaN (no segment) becomes null."""
        seqs = {name: {"n_poses": s.n_poses, "matched_by": s.matched_by, "unmatched_pred_poses": s.unmatched_pred,
                       "unmatched_gt_poses": s.unmatched_gt, "ate_raw": s.ate_raw, "ate_aligned": s.ate_aligned,
                       "rpe": s.rpe, "kitti_drift": _drift_dict(s.drift)} for name, s in self.sequences.items()}
        pooled = {"kitti_drift": _drift_dict(self.pooled_drift),
                  **{m.key: pooled_value(m, self) for m in METRICS.values() if m.stats is not None},
                  "note": "drift pooled over all segments (devkit); RMSEs pooled over all frames / pairs"}
        return finite_json({"admbench_results": RESULTS_FORMAT, "params": self.params,
                             "units": {"ate": "m", "rpe_translation": "m", "rpe_rotation": "deg",
                                       "t_rel": "%", "r_rel": "deg/100m"},
                             "sequences": seqs, "pooled": pooled})


def _drift_dict(d: DriftSegments) -> dict:
    return {"segments": d.count, "t_rel_percent": d.t_rel_percent, "r_rel_deg_per_100m": d.r_rel_deg_per_100m,
            "by_length": d.by_length(), "by_speed": d.by_speed()}


def evaluate(pred: dict, gt: dict, *, rpe_delta: float = 1, rpe_unit: str = "frames", align: str = "se3",
             frame_period_s: float = 0.1, max_diff_s: float = DEFAULT_MAX_DIFF_S, offset_s: float = 0.0) -> EvalResult:
    """Score predictions against ground truth, sequence by sequence (every key of `pred`).

    `align` picks the aligned ATE ("se3" = the paper's `*`, "sim3", or "none" for raw only). A sequence
    shorter than 100 m has no KITTI drift segment: its drift is NaN with a count of 0, not an error.
    `max_diff_s` bounds the stamp difference of a prediction / ground-truth pair when both have stamps;
    `offset_s` is added to the prediction's stamps for that pairing (evo's `--t_offset`).
    """
    if align not in pose_errors.ALIGNMENTS:
        raise ValueError(f"align must be one of {pose_errors.ALIGNMENTS}, got {align!r}")
    results = {}
    for name in pred:
        p_path = pred[name].path if isinstance(pred[name], Trajectory) else None
        if name not in gt:
            raise InputError(f"no ground truth for sequence {name!r}", path=p_path)
        m = match(pred[name], gt[name], max_diff_s=max_diff_s, offset_s=offset_s, name=name)
        p, g = m.pred.poses, m.gt.poses
        if len(p) < 2:
            raise InputError("need at least 2 poses", path=p_path or f"prediction {name}")
        try:
            results[name] = SequenceResult(
                name=name, n_poses=len(p),
                ate_raw=pose_errors.ate(g, p, "none"),
                ate_aligned=None if align == "none" else pose_errors.ate(g, p, align),
                rpe=pose_errors.rpe(g, p, rpe_delta, rpe_unit),
                drift=kitti_drift(g, p, frame_period_s=frame_period_s),
                matched_by=m.method, unmatched_pred=m.unmatched_pred, unmatched_gt=m.unmatched_gt,
            )
        except pose_errors.RotationRefused as exc:  # our reader admits 1e-4 of rounding; evo's SO(3) check is stricter
            raise InputError(f"sequence {name!r}: evo refuses a rotation ({exc}); write the poses with more "
                             f"significant digits (KITTI files use 9-10)",
                             path=p_path or f"prediction {name}") from None
    params = {"align": align, "ate": "evo APE translation part; raw = both rebased at their first pose",
              "rpe": {"delta": rpe_delta, "delta_unit": rpe_unit, "pairs": "consecutive", "library": "evo"},
              "kitti_drift": protocol_params(frame_period_s=frame_period_s),
              "association": {"with_timestamps": "nearest stamp within max_diff_s (evo's matcher, as evo_ape tum)",
                              "without": "frame by frame, equal lengths (KITTI devkit)", "max_diff_s": max_diff_s,
                              "prediction_time_offset_s": offset_s}}
    return EvalResult(results, pool([r.drift for r in results.values()]), params)
