"""KISS-ICP on the points of a store's LiDAR vertex images, degraded exactly as the learned model's input.

The registration loop is `admbench.baseline.kiss`'s (its configuration, extrinsic and body-frame mapping,
KISS-ICP's KITTI scan correction on KITTI stores), fed the valid pixels of each frame after the condition.
A frame without a scan (an outage) is not registered: the pose coasts on KISS-ICP's own constant-velocity
prediction (``last_pose @ last_delta``), which is also its initial guess when scans return.
"""

from __future__ import annotations

import numpy as np

from admbench.benchmark.method_base import Job
from admbench.degrade import conditions
from admbench.degrade.context import context_of
from admbench.degrade.lidar import image_points
from admbench.errors import InputError


def recorded_as(attrs) -> str:
    """"synthetic" for a store preprocessed from a tree `admbench synth` made (the reader's `recorded`, kept in the
    store's provenance), else "sensor"."""
    return str((attrs.get("provenance") or {}).get("recorded") or attrs.get("recorded") or "sensor")


def kiss_on_images(job: Job, sequence: str, kitti_correction: bool | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(poses, ground truth) of one sequence: KISS-ICP over the degraded vertex images."""
    from kiss_icp.kiss_icp import KissICP
    from kiss_icp.pybind import kiss_icp_pybind

    from admbench.baseline.kiss import kiss_config, lidar_extrinsic, to_body_frame
    from admbench.store import open_store

    store = open_store(job.store, verify=False)
    view = store[sequence]
    params = (store.attrs.get("params") or {}).get("lidar") or {}
    ctx = context_of(view, job.condition_seed, params)
    real_kitti = store.attrs.get("dataset") == "kitti" and recorded_as(store.attrs) != "synthetic"
    correct = real_kitti if kitti_correction is None else kitti_correction
    gone = conditions.masked_frames(job.condition, job.severity, "lidar", ctx)
    lidar_ok = view.read("lidar_valid").astype(bool) if "lidar_valid" in view else np.ones(len(view), bool)
    gt = view.read("pose")
    t_body_lidar, _ = lidar_extrinsic(view.attrs)
    odom = KissICP(kiss_config())
    lidar = np.empty((len(view), 4, 4))
    for k in range(len(view)):
        frame = view.read("lidar", k, k + 1).astype(np.float32)
        frame = conditions.apply(job.condition, job.severity, "lidar", frame, np.array([k]), ctx)
        pts = image_points(frame[0])
        if (gone is not None and gone[k]) or not lidar_ok[k] or len(pts) == 0:
            if k == 0:
                raise InputError("the first frame has no LiDAR points to start from", path=job.store, frame=k)
            odom.last_pose = odom.last_pose @ odom.last_delta      # coast: no scan this frame
        else:
            if correct:
                pts = np.asarray(kiss_icp_pybind._correct_kitti_scan(kiss_icp_pybind._Vector3dVector(pts)))
            odom.register_frame(pts, np.array([]))
        lidar[k] = odom.last_pose
    return to_body_frame(lidar, t_body_lidar, gt[0]), gt
