"""Training windows per second read from disk vs from the in-memory array cache (`train.cache_mb`).

Builds a small synthetic KITTI-layout store at the demo's resolution (LiDAR 32x256, RGB 64x192, IMU), then
reads the same shuffled windows twice in this process: with ``cache_mb=0`` (every window decoded from its
shards) and with the default cache, asserts both give identical tensors, and prints windows/s and the ratio.
    .venv/bin/python benchmarks/bench_data_loading.py [--frames 250] [--windows 300]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from admbench.cli.main import main as cli
from admbench.synth import generate_kitti
from admbench.windows.dataset import WindowDataset


def build(tmp: Path, frames: int) -> Path:
    raw = tmp / "raw"
    generate_kitti(raw, sequences=("00",), frames=frames, seed=1, image_size=(640, 192), lidar_beams=32,
                   lidar_columns=1024)
    store = tmp / "kitti.zarr"
    assert cli(["preprocess", "kitti", str(raw / "odometry" / "dataset"), "--raw", str(raw / "raw"), "-o", str(store),
                "--no-progress", "--lidar-height", "32", "--lidar-width", "256", "--rgb-height", "64",
                "--rgb-width", "192"]) == 0
    return store


def rate(data: WindowDataset, order: np.ndarray) -> tuple[float, list]:
    t0 = time.perf_counter()
    out = [data[int(i)] for i in order]
    return len(order) / (time.perf_counter() - t0), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=250)
    ap.add_argument("--windows", type=int, default=300)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        store = build(Path(tmp), args.frames)
        sensors = ["lidar", "rgb", "imu"]
        disk = WindowDataset([store], sensors, window=4, stride=2, cache_mb=0)
        mem = WindowDataset([store], sensors, window=4, stride=2, cache_mb=2048)
        order = np.random.default_rng(0).integers(0, len(disk), args.windows)
        r_disk, a = rate(disk, order)
        r_mem, b = rate(mem, order)
        assert all(torch.equal(x["inputs"][s], y["inputs"][s]) for x, y in zip(a, b) for s in sensors)
        print(f"windows of 4 steps (LiDAR 32x256, RGB 64x192, IMU), {args.windows} shuffled reads:")
        print(f"  from disk      {r_disk:8.1f} windows/s")
        print(f"  cached         {r_mem:8.1f} windows/s  (first reads fill the cache; "
              f"{mem.store(0).cache.used / 2**20:.0f} MB held)")
        print(f"  ratio cached/disk  x{r_mem / r_disk:.1f}  (identical tensors)")


if __name__ == "__main__":
    main()
