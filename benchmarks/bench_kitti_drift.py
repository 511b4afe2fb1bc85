"""KITTI drift on sequence 00 (4541 poses): vectorised `kitti_drift` vs a straightforward per-segment loop.

Both implement the devkit definition (float32 path distances, strict >, E = inv(dRES) dGT); the script
asserts they agree and prints the time of each and their ratio. Run:
    .venv/bin/python benchmarks/bench_kitti_drift.py [FIXTURES_DIR]
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

from admbench.eval import kitti_drift, read_kitti

LENGTHS = (100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0)


def loop_drift(gt: np.ndarray, pred: np.ndarray) -> tuple[float, float, int]:
    """The devkit's calcSequenceErrors written as plain Python loops (one segment at a time)."""
    dist = [np.float32(0.0)]
    for i in range(1, len(gt)):
        d = (gt[i - 1, :3, 3] - gt[i, :3, 3]).astype(np.float32)
        dist.append(np.float32(dist[-1] + np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])))
    t_sum = r_sum = 0.0
    count = 0
    for first in range(0, len(gt), 10):
        for length in LENGTHS:
            target = np.float32(dist[first] + np.float32(length))
            last = next((i for i in range(first, len(gt)) if dist[i] > target), -1)
            if last < 0:
                continue
            d_gt = np.linalg.inv(gt[first]) @ gt[last]
            d_res = np.linalg.inv(pred[first]) @ pred[last]
            err = np.linalg.inv(d_res) @ d_gt
            r_sum += math.acos(max(min(0.5 * (err[0, 0] + err[1, 1] + err[2, 2] - 1.0), 1.0), -1.0)) / length
            t_sum += float(np.linalg.norm(err[:3, 3])) / length
            count += 1
    return 100.0 * t_sum / count, 100.0 * math.degrees(r_sum / count), count


def main() -> None:
    root = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1] / "tests" / "data"
    gt = read_kitti(root / "evo_kitti00" / "KITTI_00_gt.txt").poses
    pred = read_kitti(root / "evo_kitti00" / "KITTI_00_ORB.txt").poses

    runs = []
    for _ in range(20):
        t0 = time.perf_counter()
        vec = kitti_drift(gt, pred)
        runs.append(time.perf_counter() - t0)
    t_vec = min(runs)
    t0 = time.perf_counter()
    ref = loop_drift(gt, pred)
    t_loop = time.perf_counter() - t0

    assert vec.count == ref[2], (vec.count, ref[2])
    assert abs(vec.t_rel_percent - ref[0]) <= 1e-9 * ref[0] and abs(vec.r_rel_deg_per_100m - ref[1]) <= 1e-9 * ref[1]
    print(f"KITTI 00, {len(gt)} poses, {vec.count} segments: t_rel {vec.t_rel_percent:.6f} %, "
          f"r_rel {vec.r_rel_deg_per_100m:.6f} deg/100m (loop and vectorised agree)")
    print(f"vectorised kitti_drift: {1e3 * t_vec:8.2f} ms (best of 20)   target < 50 ms: "
          f"{'met' if t_vec < 0.05 else 'NOT met'}")
    print(f"per-segment loop:       {1e3 * t_loop:8.2f} ms")
    print(f"speed-up:               {t_loop / t_vec:8.1f}x")


if __name__ == "__main__":
    main()
