"""The LiDAR's translation per step, in the axes the targets are learnt in: the geometric prior of `model.lidar_prior`.

Two consecutive scans of a rigid scene fix the motion between them. The stored spherical image already holds what
an alignment needs: each pixel's point (the vertex image) and its surface normal, and the projection itself gives
the data association (a point of scan k, moved by the current estimate into scan k-1's frame and projected, meets
the pixel it should be compared with: projective association, as KinectFusion does for depth images). A few
Gauss-Newton steps of point-to-plane ICP from the identity then give T_{k-1,k} in the LiDAR's frame, with no
neighbour search and no map. Only its translation is used (the rotation comes from the gyro, `gyro_prior`, and is
better there); the store's extrinsic turns it into the targets' axes: rel_B = E T_lidar E^-1 with E the LiDAR's
pose in the body axes (KITTI: C^T T_cam0_velo; CARLA-Loc and bags: T_body_lidar). The model then learns what the
alignment misses instead of the whole translation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from admbench.config.preprocess import LidarParams

#: Gauss-Newton steps at most; and the update (m) below which the alignment has converged.
MAX_ITERATIONS = 25
CONVERGED_M = 1e-4
#: Pairs farther apart than this (m) are not the same surface: a schedule from coarse to fine.
START_DISTANCE_M, FINAL_DISTANCE_M, SHRINK = 2.0, 0.15, 0.7
#: Fewer pairs than this (of a scan's points) leave the motion undetermined: the step gets no prior.
MIN_PAIRS = 64


def lidar_pose_in_pose_frame(dataset: str | None, attrs: Mapping[str, Any]) -> np.ndarray | None:
    """T_pose_lidar (4, 4) of a sequence from its store attributes: KITTI's T_cam0_velo, else the extrinsics'
    T_body_lidar (CARLA-Loc, bags); a store with neither has its pose on the LiDAR (as `gyro_prior` reads a
    missing IMU extrinsic), except KITTI, whose cam0 pose is not: None there."""
    if "T_cam0_velo" in attrs:
        return np.asarray(attrs["T_cam0_velo"], dtype=np.float64)
    extrinsics = attrs.get("extrinsics") or {}
    if isinstance(extrinsics, Mapping) and "T_body_lidar" in extrinsics:
        return np.asarray(extrinsics["T_body_lidar"], dtype=np.float64)
    return None if dataset == "kitti" else np.eye(4)


class Projection:
    """The store's spherical projection (`admbench.preprocess.transforms.lidar`): points -> (row, column)."""

    def __init__(self, height: int, width: int, fov_up_deg: float, fov_down_deg: float):
        self.height, self.width = int(height), int(width)
        self.fov_down = math.radians(fov_down_deg)
        self.fov = math.radians(fov_up_deg) - self.fov_down

    @classmethod
    def of_store(cls, store_attrs: Mapping[str, Any], image_shape: tuple[int, ...]) -> Projection:
        """The projection a store's LiDAR images were made with (its recorded parameters; H, W from the images)."""
        params = (store_attrs.get("params") or {}).get("lidar") or {}
        default = LidarParams()
        return cls(image_shape[-2], image_shape[-1], float(params.get("fov_up_deg", default.fov_up_deg)),
                   float(params.get("fov_down_deg", default.fov_down_deg)))

    def pixels(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) points (none at the origin) -> flat pixel index (N,) and whether it falls inside the image (N,).
        In float32, as the store's projection: a pixel is found, not a coordinate."""
        q = p.astype(np.float32)
        r = np.sqrt(np.einsum("ij,ij->i", q, q))
        u = np.arctan2(q[:, 1], q[:, 0])
        u *= -0.5 * self.width / np.pi
        u += 0.5 * self.width
        v = np.clip(q[:, 2] / r, -1.0, 1.0)
        np.arcsin(v, out=v)
        v -= self.fov_down
        v *= -self.height / self.fov
        v += self.height
        inside = (v >= 0) & (v < self.height)
        u = np.clip(u, 0, self.width - 1).astype(np.intp)
        v = np.clip(v, 0, self.height - 1).astype(np.intp)
        return v * self.width + u, inside


def _so3_exp(w: np.ndarray) -> np.ndarray:
    theta = float(np.linalg.norm(w))
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if theta < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + math.sin(theta) / theta * k + (1.0 - math.cos(theta)) / theta ** 2 * (k @ k)


def align_scans(source: np.ndarray, target: np.ndarray, projection: Projection) -> np.ndarray | None:
    """T (4, 4) taking scan ``source``'s points into scan ``target``'s frame (both (6, H, W) [normals; vertices],
    as stored), by projective point-to-plane ICP from the identity; None where too few points pair up."""
    src = source[3:].reshape(3, -1).T.astype(np.float64)
    src = src[np.einsum("ij,ij->i", src, src) > 0]
    tgt = target.reshape(6, -1).T.astype(np.float64)             # per pixel [n; v]
    usable = np.einsum("ij,ij->i", tgt[:, 3:], tgt[:, 3:]) > 0
    usable &= np.einsum("ij,ij->i", tgt[:, :3], tgt[:, :3]) > 0.25      # a pixel with a normal
    tgt[~usable, 3:] = np.inf                                     # never within reach: not paired
    rot, trans = np.eye(3), np.zeros(3)
    limit = START_DISTANCE_M
    a = np.empty((len(src), 6))
    for _ in range(MAX_ITERATIONS):
        p = src @ rot.T + trans
        pix, inside = projection.pixels(p)
        pixel = tgt[pix]
        n = pixel[:, :3]
        d = p - pixel[:, 3:]
        with np.errstate(invalid="ignore"):
            pair = inside & (np.einsum("ij,ij->i", d, d) < limit * limit)
        count = int(pair.sum())
        if count < MIN_PAIRS:
            return None
        p, n, d = p[pair], n[pair], d[pair]
        rows = a[:count]
        rows[:, 0] = p[:, 1] * n[:, 2] - p[:, 2] * n[:, 1]      # p x n: d(n.(p' - q))/dw at the current p'
        rows[:, 1] = p[:, 2] * n[:, 0] - p[:, 0] * n[:, 2]
        rows[:, 2] = p[:, 0] * n[:, 1] - p[:, 1] * n[:, 0]
        rows[:, 3:] = n
        b = -np.einsum("ij,ij->i", n, d)
        x = np.linalg.solve(rows.T @ rows + 1e-9 * np.eye(6), rows.T @ b)
        step = _so3_exp(x[:3])
        rot, trans = step @ rot, step @ trans + x[3:]
        limit = max(limit * SHRINK, FINAL_DISTANCE_M)
        if np.linalg.norm(x[3:]) < CONVERGED_M and np.linalg.norm(x[:3]) < CONVERGED_M:
            break
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rot, trans
    return out


def scan_motion(previous: np.ndarray, current: np.ndarray, projection: Projection,
                lidar_in_axes: np.ndarray) -> np.ndarray | None:
    """One step's motion T_{k-1,k} (4, 4) in the targets' axes from its two scans; None where the alignment found
    none. ``lidar_in_axes`` (4, 4): the LiDAR's pose in the targets' axes (E)."""
    motion = align_scans(current, previous, projection)
    if motion is None:
        return None
    return lidar_in_axes @ motion @ np.linalg.inv(lidar_in_axes)


def scan_translation(previous: np.ndarray, current: np.ndarray, projection: Projection,
                     lidar_in_axes: np.ndarray) -> tuple[np.ndarray, bool]:
    """One step's translation (3,) in the targets' axes, and whether the alignment found one (zero where it did
    not: the model then predicts the whole translation, as without the prior)."""
    rel = scan_motion(previous, current, projection, lidar_in_axes)
    if rel is None:
        return np.zeros(3, dtype=np.float32), False
    return rel[:3, 3].astype(np.float32), True


#: Clean steps' alignments of this process, shared by its datasets (training, validation, prediction): keyed by the
#: sequence's identity in its store (path, content hash, name) and the step's frame; 3 floats and a flag each.
_ALIGNED: dict[tuple[str, str, str, int], tuple[np.ndarray, bool]] = {}


class ScanPriors:
    """The scan translations of a dataset's windows. A step of clean scans is aligned once per process and kept
    (about 10-20 ms a step at 32x256; a step is in up to T windows, every epoch, and in validation and prediction);
    a step whose scans a degradation changed is aligned again from the scans as fed, so a LiDAR fault reaches the
    prior as it reaches the encoder."""

    def window(self, key: tuple[str, str, str], start: int, clean: np.ndarray, fed: np.ndarray, flags: np.ndarray,
               projection: Projection, lidar_in_axes: np.ndarray) -> np.ndarray:
        """(T, 3) float32 translations of the steps of a window starting at frame ``start`` of the sequence ``key``
        (store path, content hash, name): ``clean`` and ``fed`` (T+1, 6, H, W) its scans as stored and as fed
        (unmirrored), ``flags`` (T,) its LiDAR steps' validity (zero where invalid or where the alignment fails)."""
        steps = len(flags)
        out = np.zeros((steps, 3), dtype=np.float32)
        same = np.array([np.array_equal(c, f) for c, f in zip(clean, fed)])
        for i in np.flatnonzero(np.asarray(flags, dtype=bool)):
            if same[i] and same[i + 1]:
                slot = (*key, start + i + 1)
                if slot not in _ALIGNED:
                    _ALIGNED[slot] = scan_translation(clean[i], clean[i + 1], projection, lidar_in_axes)
                out[i] = _ALIGNED[slot][0]
            else:
                out[i] = scan_translation(fed[i], fed[i + 1], projection, lidar_in_axes)[0]
        return out


def aligned_steps() -> int:
    """How many clean steps this process has aligned (and keeps)."""
    return len(_ALIGNED)
