"""KISS-ICP baseline throughput: frames/s of `admbench baseline kiss-icp` (reader + KISS-ICP + pose mapping)
against bare `KissICP.register_frame` on the same scans held in memory, in one process.

    python benchmarks/bench_kiss_icp.py [KITTI_ODOMETRY_ROOT] [--repeat N]

Default data: the real 6-scan KITTI fixture of tests/data (full HDL-64E scans, ~124k points each).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("root", nargs="?", type=Path)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    from kiss_icp.kiss_icp import KissICP
    from kiss_icp.pybind import kiss_icp_pybind

    from admbench.baseline import run_kiss_icp
    from admbench.baseline.kiss import kiss_config
    from admbench.preprocess.readers.kitti import open_kitti

    with tempfile.TemporaryDirectory() as tmp:
        root = args.root
        if root is None:
            import sys

            sys.path.insert(0, str(REPO))
            from tests.conftest import unpack_real_data

            root = unpack_real_data(Path(tmp) / "data") / "kitti_odom_seq00_velodyne"
        spec = open_kitti(root, sensors=("lidar",))
        scans = [spec.sources[0].frame(k).points[:, :3].astype(np.float64) for k in range(len(spec.sources[0]))]
        n = len(scans)
        bare, wrapped = [], []
        for r in range(args.repeat):
            t0 = time.perf_counter()
            odom = KissICP(kiss_config())
            for pts in scans:
                pts = np.asarray(kiss_icp_pybind._correct_kitti_scan(kiss_icp_pybind._Vector3dVector(pts)))
                odom.register_frame(pts, np.array([]))
            bare.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            run_kiss_icp(spec, Path(tmp) / f"out{r}", progress=False)
            wrapped.append(time.perf_counter() - t0)
    b, w = min(bare), min(wrapped)
    print(f"data: {root} ({n} frames, {np.mean([len(s) for s in scans]):.0f} points/scan)")
    print(f"bare KissICP.register_frame (scans in memory): {n / b:7.2f} frames/s  (best of {args.repeat})")
    print(f"admbench baseline kiss-icp (read + register + write): {n / w:7.2f} frames/s  (best of {args.repeat})")
    print(f"overhead of reading and writing: {w / b:5.2f}x the bare time")


if __name__ == "__main__":
    main()
