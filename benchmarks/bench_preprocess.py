"""Preprocessing speed: projection + normals per real scan vs open3d KD-tree normals; pipeline frames/s.

Run: .venv/bin/python benchmarks/bench_preprocess.py [--frames 1024] [--engines local1,local2,dask1,dask2,deployed2]
Targets on 2 quiet cores: <= 4 ms per 124k-point scan for projection + normals; >= 130 frames/s with
2 local workers; Dask (LocalCluster, start-up included; "deployed": `dask scheduler` + `dask worker`
programs) >= 0.8x the local engine at the same number of workers, all compared in one run.
--dask-allocator adds one scan's projection + normals in Dask workers, as Dask starts them and with the
allocator setting every admbench worker makes (worker_setup.keep_large_blocks).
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

    from admbench.preprocess.engine.worker_setup import keep_large_blocks
    from admbench.preprocess.transforms.lidar import DEFAULTS, lidar_image, spherical_projection
    from admbench.preprocess.transforms.normals import vertex_normals

    pts = np.fromfile(FIXTURE / "sequences/00/velodyne/000000.bin", dtype=np.float32).reshape(-1, 4)
    plain_best, plain_med = _best(lambda: lidar_image(pts, DEFAULTS), repeat)
    print(f"projection + normals, {len(pts)} points, default allocator: best {plain_best * 1e3:.1f} ms, "
          f"median {plain_med * 1e3:.1f} ms")
    keep_large_blocks()   # as every preprocessing worker does
    best, med = _best(lambda: lidar_image(pts, DEFAULTS), repeat)
    print(f"projection + normals, {len(pts)} points, large blocks kept (workers): best {best * 1e3:.1f} ms, "
          f"median {med * 1e3:.1f} ms, x{plain_med / med:.2f} (target <= 4 ms)")
    proj = {k: DEFAULTS[k] for k in ("height", "width", "fov_up_deg", "fov_down_deg", "min_range", "max_range")}
    pb, pm = _best(lambda: spherical_projection(pts, **proj), repeat)
    vertex, filled, _ = spherical_projection(pts, **proj)
    nb, nm = _best(lambda: vertex_normals(vertex, filled, DEFAULTS["max_depth_jump"]), repeat)
    print(f"  of which projection: best {pb * 1e3:.1f} ms, median {pm * 1e3:.1f} ms; normals: best {nb * 1e3:.1f} ms, "
          f"median {nm * 1e3:.1f} ms (the rest: float16 image)")

    import admbench.preprocess.transforms.lidar as lidar_module

    fast_columns = lidar_module.image_columns
    lidar_module.image_columns = lidar_module._exact_columns     # the definition: numpy's float32 atan2 per point
    try:
        eb, em = _best(lambda: lidar_image(pts, DEFAULTS), repeat)
    finally:
        lidar_module.image_columns = fast_columns
    print(f"  columns from numpy's atan2 for every point (the definition, before): best {eb * 1e3:.1f} ms, median "
          f"{em * 1e3:.1f} ms; from cv2.phase, exact near boundaries (now): x{em / med:.2f} (same image, tested)")
    bench_statistics(lidar_image(pts, DEFAULTS)[0]["lidar"], repeat)

    def o3d_normals():
        pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts[:, :3].astype(np.float64)))
        pc.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(knn=20))
        pc.orient_normals_towards_camera_location(np.zeros(3))

    ob, om = _best(o3d_normals, max(3, repeat // 5))
    print(f"open3d KD-tree normals (knn=20) on the same points: best {ob * 1e3:.1f} ms, median {om * 1e3:.1f} ms; "
          f"ratio open3d / admbench (median) = {om / med:.1f}x")


def bench_statistics(image: np.ndarray, repeat: int) -> None:
    """The per-frame statistics sums of a stored LiDAR image: numpy's float16 widening and compare vs now."""
    from admbench.preprocess.engine.blocks import _channel_sums
    from admbench.preprocess.transforms.lidar import _filled

    def before():
        flat = image.reshape(image.shape[0], -1).astype(np.float32)
        m = np.any(image[3:] != 0, axis=0).reshape(-1).astype(np.float32)
        weighted = flat * m
        return [[float(m.sum(dtype=np.float64))] * flat.shape[0], weighted.sum(axis=1, dtype=np.float64).tolist(),
                np.einsum("ij,ij->i", weighted, flat, dtype=np.float64).tolist()]

    def now():
        return _channel_sums(image, _filled(image))

    if before() != now():
        raise SystemExit("statistics differ between the two paths")
    _, bm = _best(before, repeat)
    _, nm = _best(now, repeat)
    print(f"  LiDAR image statistics per frame: numpy float16 casts {bm * 1e3:.2f} ms, vectorised {nm * 1e3:.2f} ms "
          f"(x{bm / nm:.2f}, equal sums)")


def _scan_cpu_ms(path: str, reps: int, keep: bool) -> float:
    """CPU ms per projection + normals of the scan at ``path``, in the calling (Dask worker) process."""
    import time as clock

    import numpy as np

    from admbench.preprocess.engine.worker_setup import keep_large_blocks
    from admbench.preprocess.transforms.lidar import DEFAULTS, lidar_image

    if keep:
        keep_large_blocks()
    pts = np.fromfile(path, dtype=np.float32).reshape(-1, 4)
    lidar_image(pts, DEFAULTS)
    start = clock.process_time()
    for _ in range(reps):
        lidar_image(pts, DEFAULTS)
    return (clock.process_time() - start) / reps * 1e3


def bench_dask_allocator(reps: int = 30) -> None:
    """One scan's projection + normals in two Dask LocalCluster workers, alternately: as Dask starts them
    (its nanny sets MALLOC_TRIM_THRESHOLD_) and with large blocks kept (what every admbench worker does)."""
    from distributed import Client, LocalCluster

    path = str(FIXTURE / "sequences/00/velodyne/000000.bin")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=40) as cluster, Client(cluster) as client:
        plain_w, kept_w = list(client.scheduler_info()["workers"])
        plain, kept = [], []
        for _ in range(3):
            plain.append(client.submit(_scan_cpu_ms, path, reps, False, pure=False, workers=[plain_w]).result())
            kept.append(client.submit(_scan_cpu_ms, path, reps, True, pure=False, workers=[kept_w]).result())
    p, k = float(np.median(plain)), float(np.median(kept))
    print(f"projection + normals in a Dask worker, CPU per scan: as Dask starts it {p:.1f} ms, large blocks kept "
          f"{k:.1f} ms (x{p / k:.2f})", flush=True)


_FILES = sorted((FIXTURE / "sequences/00/velodyne").glob("*.bin"))
_IMAGE = np.random.default_rng(0).integers(0, 255, (376, 1241, 3), dtype=np.uint8)


class Scans:
    """Real scans read from disk (cycled), a KITTI-sized image and IMU window per frame."""
    name, sensors = "00", ("lidar", "rgb", "imu")

    def __init__(self, frames: int):
        self.frames = frames

    def __len__(self):
        return self.frames

    def attrs(self):
        return {}

    def frame(self, k):
        from admbench.preprocess.readers.base import RawFrame

        points = np.fromfile(_FILES[k % len(_FILES)], dtype=np.float32).reshape(-1, 4)
        return RawFrame(index=k, time=0.1 * k, pose=np.eye(4), points=points, rgb=_IMAGE,
                        imu=np.zeros((16, 6), np.float32), imu_valid=k > 0)


def bench_one(frames: int, engine: str, workers: int) -> None:
    from engine_bench import compare_engines

    from admbench.preprocess.readers.base import DatasetSpec

    compare_engines(lambda: DatasetSpec("bench", [Scans(frames)]), {},
                    "KITTI default (lidar 64x1024, rgb 192x640, imu)", [(engine, workers)])


def bench_pipeline(frames: int, configs) -> None:
    from engine_bench import run_isolated

    rates = run_isolated(__file__, configs, ["--frames", str(frames)])
    best2 = max((r for (e, w), r in rates.items() if w == 2), default=None)
    if best2:
        print(f"  -> KITTI odometry 00-10 (23 201 frames) at the best 2-worker rate: {23201 / best2 / 60:.0f} min; "
              "target: >= 130 frames/s with 2 local workers")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=1024)
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--engines", default="local1,local2,dask1,dask2,deployed2", help="subset, e.g. local1,local2")
    ap.add_argument("--no-scan", action="store_true", help="skip the per-scan projection/normals timing")
    ap.add_argument("--dask-allocator", action="store_true",
                    help="also time a scan in Dask workers with and without large blocks kept")
    ap.add_argument("--one", help=argparse.SUPPRESS)  # ENGINE:WORKERS, one run in this interpreter
    args = ap.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    if args.one:
        engine, workers = args.one.split(":")
        bench_one(args.frames, engine, int(workers))
        sys.exit(0)
    configs = [(c.rstrip("0123456789"), int(c[len(c.rstrip("0123456789")):])) for c in args.engines.split(",")]
    if args.dask_allocator:
        bench_dask_allocator()
    if not args.no_scan:
        bench_scan(args.repeat)
    bench_pipeline(args.frames, configs)
