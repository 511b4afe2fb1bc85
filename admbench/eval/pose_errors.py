"""ATE and RPE in plain numpy: evo's numbers (`evo_metrics`), without importing evo or scipy.

Importing evo costs `admbench eval` more than scoring a whole KITTI sequence (scipy.spatial alone is
~0.2 s), and evo's RPE converts each of thousands of pose pairs to a scipy Rotation one at a time. This
module does the same arithmetic, batched, in the same order: the rebasing and Umeyama alignment of
`evo.core.trajectory`, the pairs of `evo.core.filters`, the error poses of `evo.core.metrics` and the
rotation angle of scipy's `Rotation.from_matrix(...).as_rotvec()` (SVD orthogonalisation where the
Gramian is off by more than 1e-12, Markley's quaternion, then the rotation vector's norm). The parity
tests check it against evo itself (`tests/eval/test_pose_errors_parity.py`) and evo's command-line tools.
Where evo refuses (a rotation that is not in SO(3), no RPE pair), evo is called so that it raises its own
exception. `evo_metrics` stays the path for evo's objects (result zips, plots).
"""

from __future__ import annotations

import math

import numpy as np

from admbench.geometry.se3 import nearest_rigid

ALIGNMENTS = ("none", "se3", "sim3")
RPE_UNITS = ("frames", "m")
_EYE3 = np.eye(3)


class AlignmentError(Exception):
    """Umeyama alignment undetermined (degenerate covariance, e.g. collinear positions): evo's GeometryException."""


class RotationRefused(Exception):
    """evo's LieAlgebraException (an RPE error rotation outside SO(3)), raised without importing evo first."""


def statistics(error: np.ndarray) -> dict:
    """evo's `get_all_statistics` (the subset admbench reports) and the count, as plain floats."""
    return {"rmse": float(math.sqrt(np.mean(np.power(error, 2)))), "mean": float(np.mean(error)),
            "median": median(error), "std": float(np.std(error)), "min": float(np.min(error)),
            "max": float(np.max(error)), "count": len(error)}


def median(values: np.ndarray) -> float:
    """np.median of a 1-D array, to the bit (the middle value, or the halved sum of the middle two; NaN if any
    value is NaN), without the numpy.ma import np.median makes on its first call."""
    values = np.sort(np.asarray(values, dtype=np.float64))
    n = len(values)
    if n == 0 or np.isnan(values[-1]):   # sort puts NaN last
        return float("nan")
    return float(values[n // 2] if n % 2 else (values[n // 2 - 1] + values[n // 2]) / 2)


def _norms(vectors: np.ndarray) -> np.ndarray:
    """Row norms, rounded as evo's `np.linalg.norm(row)` (squares summed left to right; einsum rounds otherwise)."""
    return np.sqrt((vectors * vectors).sum(axis=1))


def _se3_inverse(pose: np.ndarray) -> np.ndarray:
    """evo's `lie_algebra.se3_inverse` for one pose: [R^T | -R^T t]."""
    r_inv = pose[:3, :3].transpose()
    out = np.eye(4)
    out[:3, :3] = r_inv
    out[:3, 3] = -r_inv.dot(pose[:3, 3])
    return out


def _positions(poses: np.ndarray) -> np.ndarray:
    """(N, 3) positions, C-contiguous like evo's `positions_xyz` (the layout fixes numpy's summation order)."""
    return np.ascontiguousarray(poses[:, :3, 3])


def _umeyama(x: np.ndarray, y: np.ndarray, with_scale: bool):
    """evo's `geometry.umeyama_alignment` (x, y: 3 x N views of (N, 3) positions); returns r, t, c."""
    m, n = x.shape
    mean_x = x.mean(axis=1)
    mean_y = y.mean(axis=1)
    sigma_x = 1.0 / n * (np.linalg.norm(x - mean_x[:, np.newaxis]) ** 2)
    # evo adds the outer products one after the other into zeros: a cumulative sum keeps that order.
    outer = (y - mean_y[:, np.newaxis]).T[:, :, None] * (x - mean_x[:, np.newaxis]).T[:, None, :]
    outer_sum = np.cumsum(np.concatenate([np.zeros((1, m, m)), outer]), axis=0)[-1]
    cov_xy = np.multiply(1.0 / n, outer_sum)
    u, d, v = np.linalg.svd(cov_xy)
    if np.count_nonzero(d > np.finfo(d.dtype).eps) < m - 1:
        raise AlignmentError("Degenerate covariance rank, Umeyama alignment is not possible")
    s = np.eye(m)
    if np.linalg.det(u) * np.linalg.det(v) < 0.0:
        s[m - 1, m - 1] = -1
    r = u.dot(s).dot(v)
    c = 1 / sigma_x * np.trace(np.diag(d).dot(s)) if with_scale else 1.0
    t = mean_y - np.multiply(c, r.dot(mean_x))
    return r, t, c


def _transformed_positions(transform: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Positions of `transform @ pose` for every pose (evo's `PosePath3D.transform`, left-multiplied)."""
    return _positions(np.matmul(transform, poses))


def ate_errors(gt: np.ndarray, pred: np.ndarray, align: str = "none") -> np.ndarray:
    """Per-pose position error (m) of evo's APE (translation part) under `ate`'s rules (see `evo_metrics`)."""
    if align not in ALIGNMENTS:
        raise ValueError(f"align must be one of {ALIGNMENTS}, got {align!r}")
    gt = np.asarray(gt, dtype=np.float64)
    pred = np.asarray(pred, dtype=np.float64)
    if align == "none":
        ref = _transformed_positions(_se3_inverse(nearest_rigid(gt[0])), gt)
        est = _transformed_positions(_se3_inverse(nearest_rigid(pred[0])), pred)
    else:
        ref = _positions(gt)
        r, t, c = _umeyama(_positions(pred).T, ref.T, align == "sim3")
        poses = pred
        if align == "sim3":
            poses = np.array(pred)
            poses[:, 3, :] = (0.0, 0.0, 0.0, 1.0)
            poses[:, :3, 3] = c * pred[:, :3, 3]
        transform = np.eye(4)
        transform[:3, :3] = r
        transform[:3, 3] = t
        est = _transformed_positions(transform, poses)
    return _norms(est - ref)


def ate(gt: np.ndarray, pred: np.ndarray, align: str = "none") -> dict:
    """`evo_metrics.ate`: raw (both rebased at their first pose) or Umeyama-aligned (se3 / sim3) ATE (m)."""
    try:
        errors = ate_errors(gt, pred, align)
    except AlignmentError as exc:
        nan = float("nan")
        return {"unit": "m", "align": align, "rmse": nan, "mean": nan, "median": nan, "std": nan, "min": nan,
                "max": nan, "count": 0, "note": f"alignment not possible: {exc}"}
    return {"unit": "m", "align": align, **statistics(errors)}


def rpe_pairs(pred: np.ndarray, delta: float, unit: str) -> tuple[np.ndarray, np.ndarray]:
    """evo's consecutive RPE pairs (`filters.filter_pairs_by_index` / `_by_path`), chosen on the estimate."""
    if unit == "frames":
        ids = np.arange(0, len(pred), int(delta), dtype=int)
        return ids[:-1], ids[1:]
    steps = _norms(pred[1:, :3, 3] - pred[:-1, :3, 3]).tolist()
    ids = [0]
    current = 0.0
    for i, step in enumerate(steps, start=1):
        current += step
        if current >= delta:
            ids.append(i)
            current = 0.0
    ids = np.asarray(ids, dtype=int)
    return ids[:-1], ids[1:]


def _inverse_all(poses: np.ndarray) -> np.ndarray:
    """`_se3_inverse` of every pose."""
    r_inv = np.swapaxes(poses[:, :3, :3], 1, 2)
    out = np.zeros_like(poses)
    out[:, :3, :3] = r_inv
    # evo's `r_inv.dot(t)` rounds as a matmul with the transpose made contiguous (not as a strided view)
    out[:, :3, 3] = -np.matmul(np.ascontiguousarray(r_inv), poses[:, :3, 3, None])[:, :, 0]
    out[:, 3, 3] = 1.0
    return out


def _relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """evo's `relative_se3(a, b)` = inv(a) @ b, pose by pose."""
    return np.matmul(_inverse_all(a), b)


def _is_so3(rotations: np.ndarray) -> np.ndarray:
    """evo's `is_so3` per rotation: det and R^T R within np.allclose(atol=1e-6) of 1 and I."""
    det_ok = np.abs(np.linalg.det(rotations) - 1.0) <= 1e-6 + 1e-5
    gram = np.matmul(np.swapaxes(rotations, 1, 2), rotations)
    return det_ok & np.all(np.abs(gram - _EYE3) <= 1e-6 + 1e-5 * _EYE3, axis=(1, 2))


def rotation_angles_deg(rotations: np.ndarray) -> np.ndarray:
    """|rotation vector| in degrees of each rotation, as scipy's `Rotation.from_matrix(r).as_rotvec()`."""
    matrix = np.array(rotations, dtype=np.float64)
    gram = np.matmul(matrix, np.swapaxes(matrix, 1, 2))
    off = ~np.all(np.isclose(gram, _EYE3, atol=1e-12), axis=(1, 2))
    if off.any():
        u, _, vt = np.linalg.svd(matrix[off])
        matrix[off] = u @ vt
    trace = matrix[:, 0, 0] + matrix[:, 1, 1] + matrix[:, 2, 2]
    decision = np.stack([matrix[:, 0, 0], matrix[:, 1, 1], matrix[:, 2, 2], trace], axis=1)
    choice = np.argmax(decision, axis=1)
    quat = np.empty((len(matrix), 4))
    rows = np.arange(len(matrix))
    for i in range(3):
        sel = rows[choice == i]
        j, k = (i + 1) % 3, (i + 2) % 3
        m = matrix[sel]
        quat[sel, i] = 1 - trace[sel] + 2 * m[:, i, i]
        quat[sel, j] = m[:, j, i] + m[:, i, j]
        quat[sel, k] = m[:, k, i] + m[:, i, k]
        quat[sel, 3] = m[:, k, j] - m[:, j, k]
    sel = rows[choice == 3]
    m = matrix[sel]
    quat[sel, 0] = m[:, 2, 1] - m[:, 1, 2]
    quat[sel, 1] = m[:, 0, 2] - m[:, 2, 0]
    quat[sel, 2] = m[:, 1, 0] - m[:, 0, 1]
    quat[sel, 3] = 1 + trace[sel]
    q0, q1, q2, q3 = quat.T
    quat /= np.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)[:, None]
    flip = (q3 < 0) | ((q3 == 0) & ((q0 < 0) | ((q0 == 0) & ((q1 < 0) | ((q1 == 0) & (q2 < 0))))))
    quat[flip] *= -1.0
    # libm's atan2 and sin (as scipy's Cython calls them): numpy's SIMD loops may round them otherwise
    angle = np.array([2 * math.atan2(n, w) for n, w in zip(np.sqrt(q0 * q0 + q1 * q1 + q2 * q2).tolist(),
                                                             q3.tolist())])
    angle2 = angle * angle
    large = np.array([0.0 if a <= 1e-3 else a / math.sin(a / 2) for a in angle.tolist()])
    scale = np.where(angle <= 1e-3, 2 + angle2 / 12 + 7 * angle2 * angle2 / 2880, large)
    rotvec = scale[:, None] * quat[:, :3]
    return np.abs(np.rad2deg(_norms(rotvec)))


def rpe_errors(gt: np.ndarray, pred: np.ndarray, delta: float = 1, unit: str = "frames") -> dict[str, np.ndarray]:
    """evo's RPE per pair, {"translation": m, "rotation": deg}, consecutive pairs `delta` apart (`rpe`'s rules)."""
    if unit not in RPE_UNITS:
        raise ValueError(f"unit must be one of {RPE_UNITS}, got {unit!r}")
    gt = np.asarray(gt, dtype=np.float64)
    pred = np.asarray(pred, dtype=np.float64)
    if delta < 0 or (unit == "frames" and not float(delta).is_integer()):
        return _rpe_by_evo(gt, pred, delta, unit)   # evo's MetricsException
    first, last = rpe_pairs(pred, delta, unit)
    if len(first) == 0:
        return _rpe_by_evo(gt, pred, delta, unit)   # evo's FilterException
    error = _relative(_relative(gt[first], gt[last]), _relative(pred[first], pred[last]))
    rotations = error[:, :3, :3]
    if not _is_so3(rotations).all():
        return _rpe_by_evo(gt, pred, delta, unit)
    return {"translation": _norms(error[:, :3, 3]), "rotation": rotation_angles_deg(rotations)}


def _rpe_by_evo(gt: np.ndarray, pred: np.ndarray, delta: float, unit: str) -> dict[str, np.ndarray]:
    """evo's own RPE, for what the numpy path would refuse: evo raises its exception (no pair, a bad delta), a
    rotation outside SO(3) becomes `RotationRefused`; were evo to accept it after all, its numbers are used."""
    from evo.core.lie_algebra import LieAlgebraException

    from admbench.eval import evo_metrics

    try:
        return {key: metric.error for key, metric in evo_metrics.rpe_metrics(gt, pred, delta, unit).items()}
    except LieAlgebraException as exc:
        raise RotationRefused(str(exc)) from None


def rpe(gt: np.ndarray, pred: np.ndarray, delta: float = 1, unit: str = "frames") -> dict:
    """`evo_metrics.rpe`: translation (m) and rotation (deg) RPE statistics over consecutive pairs."""
    out = {"delta": delta, "delta_unit": unit}
    for key, errors in rpe_errors(gt, pred, delta, unit).items():
        out[key] = {"unit": "m" if key == "translation" else "deg", **statistics(errors)}
    return out
