"""Throughput of `admbench synth kitti`: a 300-frame KITTI-layout sequence, frames/s per configuration.

All configurations run from this one process. The baseline is the real-sensor defaults (HDL-64E
64 x 2083, 1241x376 camera with shadows) rendered without frame workers; each other configuration
prints its time and its speed ratio against it.
Then one CARLA-Loc-layout town (3 weathers x static/dynamic) at the demo's sensor sizes, one process
against one per core. Usage: .venv/bin/python benchmarks/bench_synth.py [--frames 300] [--only NAME]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

from admbench.synth import generate_carla_loc, generate_kitti
from admbench.synth.carla_loc import CarlaSensors

CONFIGS = {
    "defaults, 1 process (64x2083 LiDAR, 1241x376 cam)": {"workers": 1},
    "defaults, one process per core": {},
    "no shadows, 1 process": {"shadows": False, "workers": 1},
    "half-size camera 620x188, 1 process": {"image_size": (620, 188), "workers": 1},
    "CPU demo (32x512 LiDAR, 310x94 camera), 1 process": {"lidar_beams": 32, "lidar_columns": 512,
                                                          "image_size": (310, 94), "workers": 1},
    "CPU demo, one process per core": {"lidar_beams": 32, "lidar_columns": 512, "image_size": (310, 94)},
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--only", default=None, help="run only configurations whose name contains this text")
    args = ap.parse_args()
    base = None
    for name, kw in CONFIGS.items():
        if args.only and args.only not in name and base is not None:
            continue
        tmp = Path(tempfile.mkdtemp(prefix="bench_synth_"))
        try:
            t0 = time.perf_counter()
            s = generate_kitti(tmp / "out", frames=args.frames, seed=0, **kw)
            dt = time.perf_counter() - t0
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        base = base or dt
        pts = s["sequences"]["00"]["mean_points_per_scan"]
        print(f"{name:52s} {args.frames} frames {dt:7.1f} s  {args.frames / dt:6.2f} frames/s  "
              f"{pts:9.0f} pts/scan  speed x{base / dt:.2f} vs defaults", flush=True)

    demo_sensors = CarlaSensors(lidar_channels=32, lidar_points_per_second=32 * 512 * 10, camera_width=320,
                                camera_height=240)
    carla_base = None
    for workers in (1, None):
        tmp = Path(tempfile.mkdtemp(prefix="bench_synth_carla_"))
        try:
            t0 = time.perf_counter()
            generate_carla_loc(tmp / "out", towns=("Town01",), frames=args.frames, seed=0, sensors=demo_sensors,
                               workers=workers)
            dt = time.perf_counter() - t0
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        carla_base = carla_base or dt
        name = f"CARLA-Loc town, demo sizes, {'1 process' if workers == 1 else 'one process per core'}"
        print(f"{name:52s} {args.frames} frames {dt:7.1f} s  {args.frames / dt:6.2f} frames/s  "
              f"speed x{carla_base / dt:.2f} vs 1 process", flush=True)


if __name__ == "__main__":
    main()
