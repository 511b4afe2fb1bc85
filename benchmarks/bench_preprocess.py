"""Preprocessing speed: projection + normals per real scan vs open3d KD-tree normals; pipeline frames/s.

Run: .venv/bin/python benchmarks/bench_preprocess.py [--frames 128]
Targets: <= 10 ms per 124k-point scan for projection + normals; >= 20 frames/s with 2 workers.
"""

from __future__ import annotations

import argparse
import atexit
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from tests.conftest import unpack_real_data  # noqa: E402  (the real KITTI samples of tests/data)

_DATA = Path(tempfile.mkdtemp(prefix="admbench-bench-"))
atexit.register(shutil.rmtree, _DATA, ignore_errors=True)
FIXTURE = unpack_real_data(_DATA / "data") / "kitti_odom_seq00_velodyne"


def _best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times), float(np.median(times))


def bench_scan(repeat: int) -> None:
    import open3d as o3d

    from admbench.preprocess.lidar import DEFAULTS, lidar_image, spherical_projection
    from admbench.preprocess.normals import vertex_normals

    pts = np.fromfile(FIXTURE / "sequences/00/velodyne/000000.bin", dtype=np.float32).reshape(-1, 4)
    best, med = _best(lambda: lidar_image(pts, DEFAULTS), repeat)
    print(f"projection + normals, {len(pts)} points: best {best * 1e3:.1f} ms, median {med * 1e3:.1f} ms "
          "(target <= 10 ms)")
    proj = {k: DEFAULTS[k] for k in ("height", "width", "fov_up_deg", "fov_down_deg", "min_range", "max_range")}
    pb, pm = _best(lambda: spherical_projection(pts, **proj), repeat)
    vertex, filled, _ = spherical_projection(pts, **proj)
    nb, nm = _best(lambda: vertex_normals(vertex, filled, DEFAULTS["max_depth_jump"]), repeat)
    print(f"  of which projection: best {pb * 1e3:.1f} ms, median {pm * 1e3:.1f} ms; normals: best {nb * 1e3:.1f} ms, "
          f"median {nm * 1e3:.1f} ms (the rest: float16 image)")

    def o3d_normals():
        pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts[:, :3].astype(np.float64)))
        pc.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(knn=20))
        pc.orient_normals_towards_camera_location(np.zeros(3))

    ob, om = _best(o3d_normals, max(3, repeat // 5))
    print(f"open3d KD-tree normals (knn=20) on the same points: best {ob * 1e3:.1f} ms, median {om * 1e3:.1f} ms; "
          f"ratio open3d / admbench (median) = {om / med:.1f}x")


def bench_pipeline(frames: int) -> None:
    from admbench.preprocess.base import DatasetSpec, RawFrame
    from admbench.preprocess.pipeline import run_preprocess

    scans = [np.fromfile(p, dtype=np.float32).reshape(-1, 4)
             for p in sorted((FIXTURE / "sequences/00/velodyne").glob("*.bin"))]
    rng = np.random.default_rng(0)
    image = rng.integers(0, 255, (376, 1241, 3), dtype=np.uint8)

    class Scans:
        """Real scans cycled, a KITTI-sized image and IMU window per frame (reading cost excluded)."""
        name, sensors = "00", ("lidar", "rgb", "imu")

        def __len__(self):
            return frames

        def attrs(self):
            return {}

        def frame(self, k):
            return RawFrame(index=k, time=0.1 * k, pose=np.eye(4), points=scans[k % len(scans)], rgb=image,
                            imu=np.zeros((16, 6), np.float32), imu_valid=k > 0)

    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            s = run_preprocess(DatasetSpec("bench", [Scans()]), Path(tmp) / "s.zarr", progress=False,
                               workers=workers)
            print(f"pipeline, {workers} worker(s): {s.frames / s.seconds:.1f} frames/s "
                  f"({s.frames} frames, {s.seconds:.1f} s); {s.bytes_written / s.frames / 1e3:.0f} kB per frame "
                  "in the store (lidar 64x1024 + rgb 192x640 + imu)")
            if workers == 2:
                eta = 23201 / (s.frames / s.seconds) / 60
                print(f"  -> KITTI odometry 00-10 (23 201 frames) at this rate: {eta:.0f} min (target < 20 min)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=128)
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    bench_scan(args.repeat)
    bench_pipeline(args.frames)
