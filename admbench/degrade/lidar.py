"""LiDAR faults on the store's frames (6, H, W): normal image (channels 0:3), vertex image (3:6), empty pixel 0.

Window operations ``(x, level, rng) -> x`` on (F, 6, H, W) (training's ``lidar=KIND``, ``predict --degrade``)
change the stored channels directly and draw from the window's generator.

Condition operations (the benchmark's ``lidar-*``) treat the vertex image as points (each filled pixel is one
point): every `VertexOp` maps a (3, H, W) vertex image to a new one; `degrade_lidar_frames` then recomputes
the normal image with the project's own `vertex_normals` (so the model sees normals consistent with the
degraded points) and rounds both to float16, the store's precision. `image_points` turns a vertex image into
the point cloud KISS-ICP registers, so both kinds of method see the same degraded scan.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from admbench.degrade.context import SequenceContext
from admbench.preprocess.transforms.normals import DEFAULT_MAX_DEPTH_JUMP, vertex_normals

#: (vertex (3,H,W), level, frame index, context, condition name) -> vertex
VertexOp = Callable[[np.ndarray, float, int, SequenceContext, str], np.ndarray]


def range_limit(x: np.ndarray, max_range: float, rng: np.random.Generator | None = None) -> np.ndarray:
    """Pixels whose return lies beyond ``max_range`` metres emptied (normals and vertex; draws nothing)."""
    far = np.linalg.norm(x[:, 3:6], axis=1, keepdims=True) > max_range
    return np.where(far, 0.0, x).astype(np.float32)


def pixel_dropout(x: np.ndarray, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """Each pixel of each frame emptied with probability ``fraction``."""
    lost = rng.random((x.shape[0], 1) + x.shape[2:]) < fraction
    return np.where(lost, 0.0, x).astype(np.float32)


def vertex_noise(x: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Gaussian noise of ``sigma`` metres on each coordinate of the filled vertex pixels (normals kept)."""
    hit = (x[:, 3:6] != 0).any(axis=1, keepdims=True)
    out = x.copy()
    out[:, 3:6] += np.where(hit, rng.normal(0.0, sigma, out[:, 3:6].shape), 0.0).astype(np.float32)
    return out


def filled(vertex: np.ndarray) -> np.ndarray:
    """(H, W) bool: pixels holding a point (an empty pixel is all zero)."""
    return (vertex != 0).any(axis=0)


def image_points(lidar: np.ndarray) -> np.ndarray:
    """(N, 3) float64 points of one stored LiDAR frame (6, H, W) or vertex image (3, H, W)."""
    vertex = np.asarray(lidar, dtype=np.float32)
    vertex = vertex[3:6] if vertex.shape[0] == 6 else vertex
    return np.ascontiguousarray(vertex[:, filled(vertex)].T, dtype=np.float64)


def with_normals(vertex: np.ndarray, max_depth_jump: float = DEFAULT_MAX_DEPTH_JUMP) -> np.ndarray:
    """(6, H, W) float32 frame: ``vertex`` rounded to the store's float16, then its normals (also rounded)."""
    vertex = np.asarray(vertex, dtype=np.float32).astype(np.float16).astype(np.float32)
    normals = vertex_normals(vertex, filled(vertex), max_depth_jump).astype(np.float16).astype(np.float32)
    return np.concatenate([normals, vertex])


def degrade_lidar_frames(op: VertexOp, raw: np.ndarray, frames: np.ndarray, level: float,
                         ctx: SequenceContext, name: str) -> np.ndarray:
    """Frames (F, 6, H, W) of sequence frames ``frames``, each degraded by ``op`` and given new normals."""
    jump = float(ctx.lidar_params.get("max_depth_jump", DEFAULT_MAX_DEPTH_JUMP))
    out = np.empty_like(raw, dtype=np.float32)
    for i, f in enumerate(frames):
        out[i] = with_normals(op(np.asarray(raw[i, 3:6], np.float32), level, int(f), ctx, name), jump)
    return out


def range_cut(vertex: np.ndarray, max_range: float, frame: int, ctx: SequenceContext, name: str) -> np.ndarray:
    """Fog: returns beyond ``max_range`` metres vanish."""
    far = np.linalg.norm(vertex, axis=0) > max_range
    return np.where(far[None], 0.0, vertex).astype(np.float32)


def point_dropout(vertex: np.ndarray, fraction: float, frame: int, ctx: SequenceContext, name: str) -> np.ndarray:
    """Each point is lost with probability ``fraction``, drawn anew per frame."""
    lost = ctx.rng(name, frame).random(vertex.shape[1:]) < fraction
    return np.where(lost[None], 0.0, vertex).astype(np.float32)


def lost_rings(height: int, fraction: float, ctx: SequenceContext, name: str) -> np.ndarray:
    """Rows (rings) lost for the whole sequence: a dead laser stays dead, so they are drawn once per sequence."""
    count = int(round(fraction * height))
    return np.sort(ctx.rng(name, "rings").permutation(height)[:count])


def beam_loss(vertex: np.ndarray, fraction: float, frame: int, ctx: SequenceContext, name: str) -> np.ndarray:
    """Whole rings (image rows) missing, the same rings on every frame of the sequence."""
    out = vertex.copy()
    out[:, lost_rings(vertex.shape[1], fraction, ctx, name)] = 0.0
    return out


def range_noise(vertex: np.ndarray, sigma: float, frame: int, ctx: SequenceContext, name: str) -> np.ndarray:
    """Gaussian noise of ``sigma`` metres on each return's range (along its ray)."""
    r = np.linalg.norm(vertex, axis=0)
    hit = r > 0
    noisy = np.maximum(r + ctx.rng(name, frame).normal(0.0, sigma, r.shape), 0.05)
    scale = np.where(hit, noisy / np.where(hit, r, 1.0), 0.0)
    return (vertex * scale[None]).astype(np.float32)


def axis_angle(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """Rotation matrix of ``angle_rad`` about unit ``axis`` (Rodrigues)."""
    k = np.asarray(axis, np.float64) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle_rad) * kx + (1 - np.cos(angle_rad)) * kx @ kx


def mount_error(ctx: SequenceContext, name: str, sensor: str, degrees: float) -> np.ndarray:
    """A sensor's fixed rotation error of ``degrees`` about an axis drawn once per (sequence, sensor)."""
    axis = ctx.rng(name, sensor).normal(size=3)
    return axis_angle(axis, np.radians(degrees))


def misaligned(vertex: np.ndarray, degrees: float, frame: int, ctx: SequenceContext, name: str) -> np.ndarray:
    """The LiDAR mounted ``degrees`` off its calibrated extrinsic: every point rotated, each in its own pixel.

    Projecting the rotated points again would drop 13-22 % of them (two points in one pixel) and leave holes a
    rotated sensor would not have (it still scans densely in its own frame); at 1-3° a point moves 1-3 pixels,
    so keeping each in its pixel is the closer picture of the rotated sensor's image.
    """
    rot = mount_error(ctx, name, "lidar", degrees).astype(np.float32)
    hit = filled(vertex)
    out = np.einsum("ij,jhw->ihw", rot, vertex).astype(np.float32)
    return np.where(hit[None], out, 0.0).astype(np.float32)


def outage_span(n_frames: int, fraction: float, ctx: SequenceContext, name: str) -> np.ndarray:
    """Bool per frame: one contiguous span of ``fraction`` of the sequence with no LiDAR (placed by the seed)."""
    length = int(round(fraction * n_frames))
    mask = np.zeros(n_frames, bool)
    if length <= 0:
        return mask
    length = min(length, n_frames - 2)          # frames 0 and the last stay: a trajectory needs an anchor
    start = int(ctx.rng(name, "span").integers(1, n_frames - length))
    mask[start:start + length] = True
    return mask
