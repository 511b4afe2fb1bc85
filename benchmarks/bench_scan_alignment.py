"""The scan prior's cost: one step's projective point-to-plane alignment (`admbench.windows.scan_alignment`) against
KISS-ICP registering the same scans' points (its pipeline's per-frame cost), on one synthetic KITTI-layout drive at
the demo's 32 x 256. Prints ms per step of each, their ratio, and each one's per-step translation error against the
ground truth. Run:
    .venv/bin/python benchmarks/bench_scan_alignment.py [--frames 120]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=120)
    args = ap.parse_args()

    from kiss_icp.kiss_icp import KissICP

    from admbench.baseline.kiss import kiss_config
    from admbench.degrade.lidar import image_points
    from admbench.geometry.se3 import relative_motions
    from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
    from admbench.preprocess.readers.kitti import open_kitti
    from admbench.store import open_store
    from admbench.synth import generate_kitti
    from admbench.windows.motion_frame import pose_frame_rotation, to_body
    from admbench.windows.scan_alignment import Projection, lidar_pose_in_pose_frame, scan_motion

    with tempfile.TemporaryDirectory() as tmp:
        raw, path = Path(tmp) / "raw", Path(tmp) / "k.zarr"
        generate_kitti(raw, sequences=("00",), frames=args.frames, seed=0, image_size=(310, 94), lidar_beams=32,
                       lidar_columns=512, workers=1)
        spec = open_kitti(raw / "odometry" / "dataset", sensors=("lidar",))
        run_preprocess({"lidar": {"height": 32, "width": 256}}, PreprocessRequest(spec, path, workers=1,
                                                                                  progress=False))
        store = open_store(path)
        view = store["00"]
        lidar = view.read("lidar").astype(np.float32)
        c = pose_frame_rotation("kitti")
        axes = np.eye(4)
        axes[:3, :3] = c
        mount = lidar_pose_in_pose_frame("kitti", dict(view.attrs))
        e = np.linalg.inv(axes) @ mount
        truth = to_body(relative_motions(view.read("pose")), c)[:, :3, 3]
        projection = Projection.of_store(store.attrs, lidar.shape)

        t0 = time.perf_counter()
        ours = np.array([scan_motion(lidar[k - 1], lidar[k], projection, e)[:3, 3] for k in range(1, len(lidar))])
        t_ours = (time.perf_counter() - t0) / (len(lidar) - 1)

        odom = KissICP(kiss_config())
        poses = []
        t0 = time.perf_counter()
        for k in range(len(lidar)):
            odom.register_frame(image_points(lidar[k]), np.array([]))
            poses.append(odom.last_pose.copy())
        t_kiss = (time.perf_counter() - t0) / len(lidar)
        kiss = relative_motions(np.stack(poses))       # in the LiDAR's frame: into the body axes as ours
        kiss = np.stack([e @ m @ np.linalg.inv(e) for m in kiss])[:, :3, 3]

    def rms(d):   # rms and median of the per-step error (KISS-ICP's first steps, before its map, are its worst)
        n = np.linalg.norm(d, axis=1)
        return f"{100 * float(np.sqrt(np.mean(n ** 2))):.2f} cm rms, median {100 * float(np.median(n)):.2f} cm"
    print(f"{len(lidar) - 1} steps of 32 x 256 scans")
    print(f"scan alignment (projective point-to-plane): {1e3 * t_ours:6.2f} ms/step, translation error "
          f"{rms(ours - truth)}")
    print(f"KISS-ICP register_frame on the same points: {1e3 * t_kiss:6.2f} ms/frame, translation error "
          f"{rms(kiss - truth)}")
    print(f"ratio (alignment / KISS-ICP): {t_ours / t_kiss:.2f}")


if __name__ == "__main__":
    main()
