"""One sequence of a store into a recording: LiDAR points in the world, camera frames, radar grid, ground truth.

Only what the sequence holds is logged, and only valid sensor frames (a `<stream>_valid` false frame is zeros
in the store). Frames are read one at a time, every ``every``-th, so a long drive records quickly.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from admbench.view.points import height_colours, lidar_to_body, subsample, to_world, vertex_points
from admbench.view.sdk import Recording

#: Doppler velocities beyond this (m/s) share the end colours of the radar grid.
DOPPLER_RANGE = 10.0


@dataclass
class Logged:
    """What a recording holds for one sequence (returned so the caller can say it)."""

    frames: list[int] = field(default_factory=list)
    streams: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def z_up(dataset: str | None) -> bool:
    """Whether a dataset's world has z up (CARLA-Loc, bags, synthetic toys) rather than KITTI cam0's y down."""
    return dataset != "kitti"


def log_world(rec: Recording, prefix: str, dataset: str | None) -> None:
    """The world's axes, so the viewer shows the ground plane the right way up."""
    coords = rec.rr.ViewCoordinates.RIGHT_HAND_Z_UP if z_up(dataset) else rec.rr.ViewCoordinates.RDF
    rec.log(f"{prefix}/world", coords, static=True)


def log_path(rec: Recording, path: str, poses: np.ndarray, colour: tuple[int, int, int]) -> None:
    """A whole trajectory as one line (static: it holds for every frame); non-finite poses are left out."""
    xyz = np.asarray(poses, np.float64)[:, :3, 3]
    xyz = xyz[np.all(np.isfinite(xyz), axis=1)]
    rec.log(path, rec.rr.LineStrips3D([xyz.astype(np.float32)], colors=[colour]), static=True)


def radar_images(bev: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Hb, Wb) uint8 images of one (3, Hb, Wb) radar grid: detection density (scaled to its maximum) and
    Doppler velocity (128 = still, ±DOPPLER_RANGE m/s at the ends)."""
    bev = np.nan_to_num(np.asarray(bev, np.float32))
    density = bev[0] / max(float(bev[0].max()), 1e-6)
    doppler = np.clip(bev[2] / DOPPLER_RANGE, -1.0, 1.0) * 0.5 + 0.5
    return (density * 255).astype(np.uint8), (doppler * 255).astype(np.uint8)


def _valid(seq, stream: str, n: int) -> np.ndarray:
    name = f"{stream}_valid"
    return seq.read(name).astype(bool) if name in seq else np.ones(n, bool)


def log_store_sequence(rec: Recording, prefix: str, store, name: str, *, every: int = 1,
                       max_points: int | None = 20000) -> Logged:
    """Log sequence ``name`` of an opened store under ``prefix``; the frame timeline is the store's frame index."""
    rr = rec.rr
    seq = store[name]
    n = len(seq)
    times = seq.read("time") if "time" in seq else np.full(n, np.nan)
    poses = seq.read("pose")
    frame_valid = _valid(seq, "frame", n) & np.all(np.isfinite(poses.reshape(n, -1)), axis=1)
    logged = Logged(streams=[s for s in ("lidar", "rgb", "radar_bev") if s in seq])
    log_world(rec, prefix, store.attrs.get("dataset"))
    log_path(rec, f"{prefix}/world/ground_truth", poses, (60, 200, 80))
    T_body_lidar, key = lidar_to_body(seq.attrs)
    if "lidar" in seq and key is None:
        logged.notes.append(f"sequence {name}: no LiDAR extrinsic recorded; points placed with the LiDAR at the body")
    valid = {"lidar": _valid(seq, "lidar", n), "rgb": _valid(seq, "rgb", n), "radar_bev": _valid(seq, "radar", n)}
    t0 = float(np.nanmin(times)) if np.any(np.isfinite(times)) else 0.0
    for k in range(0, n, max(1, int(every))):
        if not frame_valid[k]:
            continue
        rec.at(k, float(times[k]) - t0)
        logged.frames.append(k)
        pose = poses[k]
        rec.log(f"{prefix}/world/body", rr.Transform3D(translation=pose[:3, 3], mat3x3=pose[:3, :3]))
        if "lidar" in seq and valid["lidar"][k]:
            local = subsample(vertex_points(seq.read("lidar", k, k + 1)[0]), max_points)
            rec.log(f"{prefix}/world/lidar", rr.Points3D(to_world(local, pose, T_body_lidar),
                                                          colors=height_colours(local), radii=0.05))
        if "rgb" in seq and valid["rgb"][k]:
            rec.log(f"{prefix}/camera/rgb",
                    rr.Image(np.ascontiguousarray(seq.read("rgb", k, k + 1)[0].transpose(1, 2, 0))))
        if "radar_bev" in seq and valid["radar_bev"][k]:
            density, doppler = radar_images(seq.read("radar_bev", k, k + 1)[0])
            rec.log(f"{prefix}/radar/density", rr.Image(density, color_model="L"))
            rec.log(f"{prefix}/radar/doppler", rr.Image(doppler, color_model="L"))
    return logged
