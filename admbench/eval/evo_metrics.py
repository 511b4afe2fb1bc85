"""ATE and RPE through evo's API (evo.core.metrics), so numbers match `evo_ape` / `evo_rpe` exactly.

Raw ATE rebases both trajectories at their first pose (T_0^-1 T_k) before comparing; aligned ATE
(the paper's `*`) uses evo's Umeyama alignment, SE(3) or Sim(3). RPE rotation is reported in degrees.
`evaluate` scores with the numpy twin `pose_errors` (the same numbers, without importing evo and scipy);
this module serves what needs evo's own objects (result zips, plots) and is the reference the parity
tests hold `pose_errors` to.
"""

from __future__ import annotations

import copy

import numpy as np
from evo.core import lie_algebra, metrics
from evo.core.geometry import GeometryException
from evo.core.trajectory import PosePath3D

from admbench.geometry.se3 import nearest_rigid

ALIGNMENTS = ("none", "se3", "sim3")
RPE_UNITS = ("frames", "m")


def _path(poses: np.ndarray) -> PosePath3D:
    return PosePath3D(poses_se3=[np.array(p, dtype=np.float64) for p in poses])


def _rebased(path: PosePath3D) -> PosePath3D:
    """T_0^-1 T_k with T_0 made exactly rigid: a first pose printed with 9 decimals (diagonal 0.99999994)
    would otherwise scale every later position by its round-off."""
    out = copy.deepcopy(path)
    out.transform(lie_algebra.se3_inverse(nearest_rigid(out.poses_se3[0])), right_mul=False)
    return out


def _stats(metric) -> dict:
    stats = metric.get_all_statistics()
    out = {k: float(stats[k]) for k in ("rmse", "mean", "median", "std", "min", "max")}
    out["count"] = int(len(metric.error))
    return out


def ate(gt: np.ndarray, pred: np.ndarray, align: str = "none") -> dict:
    """Absolute trajectory error of positions (m): evo's APE, translation part.

    `align="none"` rebases both at their first pose; "se3" / "sim3" align the prediction to the ground truth
    with evo's Umeyama (`correct_scale` for sim3), as `evo_ape -a` / `-as`.
    """
    try:
        ape, _, _ = ape_metric(gt, pred, align)
    except GeometryException as exc:
        # e.g. collinear positions (a straight synthetic run): the alignment is undetermined
        nan = float("nan")
        return {"unit": "m", "align": align, "rmse": nan, "mean": nan, "median": nan, "std": nan, "min": nan,
                "max": nan, "count": 0, "note": f"alignment not possible: {exc}"}
    return {"unit": "m", "align": align, **_stats(ape)}


def ape_metric(gt: np.ndarray, pred: np.ndarray, align: str = "none"):
    """evo's processed APE (translation part) and the reference / estimate paths it compared (`ate`'s rules)."""
    if align not in ALIGNMENTS:
        raise ValueError(f"align must be one of {ALIGNMENTS}, got {align!r}")
    ref, est = _path(gt), _path(pred)
    if align == "none":
        ref, est = _rebased(ref), _rebased(est)
    else:
        est.align(ref, correct_scale=(align == "sim3"))
    ape = metrics.APE(metrics.PoseRelation.translation_part)
    ape.process_data((ref, est))
    return ape, ref, est


def rpe(gt: np.ndarray, pred: np.ndarray, delta: float = 1, unit: str = "frames") -> dict:
    """Relative pose error over pairs `delta` apart (frames, or metres of path): translation (m), rotation (deg).

    evo's RPE with consecutive (not all) pairs, no alignment: the numbers `evo_rpe kitti` prints.
    """
    out = {"delta": delta, "delta_unit": unit}
    for key, metric in rpe_metrics(gt, pred, delta, unit).items():
        out[key] = {"unit": "m" if key == "translation" else "deg", **_stats(metric)}
    return out


def rpe_metrics(gt: np.ndarray, pred: np.ndarray, delta: float = 1, unit: str = "frames") -> dict:
    """evo's processed RPE metrics, {"translation": m, "rotation": deg}, consecutive pairs (`rpe`'s rules)."""
    if unit not in RPE_UNITS:
        raise ValueError(f"unit must be one of {RPE_UNITS}, got {unit!r}")
    evo_unit = metrics.Unit.frames if unit == "frames" else metrics.Unit.meters
    ref, est = _path(gt), _path(pred)
    out = {}
    for key, relation in (("translation", metrics.PoseRelation.translation_part),
                          ("rotation", metrics.PoseRelation.rotation_angle_deg)):
        metric = metrics.RPE(relation, delta=delta, delta_unit=evo_unit, all_pairs=False)
        metric.process_data((ref, est))
        out[key] = metric
    return out
