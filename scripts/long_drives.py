"""Build the demo's held-out drives long enough for every KITTI protocol length (100-800 m).

The demo's held-out drives are 250 frames (~150-200 m): KITTI's t_rel then rests on 100-200 m segments only.
This builds the same drives (the demo's world, sensor sizes, drive numbers and store resolution; only the
frame count differs) with enough frames that each drive is longer than 800 m, preprocessed into one store:

    .venv/bin/python scripts/long_drives.py OUT [--frames 1400] [--sequences 05,07,10] [--scene tunnel]

OUT/raw/odometry/dataset (the raw scans, for the benchmark's `--raw`) and OUT/kitti_test_long.zarr; each drive's
path length is printed. With `--scene tunnel`, the same drives through the tunnel world (OUT/raw_tunnel,
OUT/kitti_test_long_tunnel.zarr: the benchmark's `--scene tunnel=STORE`). docs/benchmark.md's tables were
measured on these stores.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def path_length(poses: np.ndarray) -> float:
    """Metres driven: the sum of the steps between consecutive positions."""
    return float(np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1).sum())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", type=Path)
    p.add_argument("--frames", type=int, default=1400)
    p.add_argument("--sequences", default="05,07,10")
    p.add_argument("--scene", default="", help="'tunnel': the same drives through the tunnel world")
    args = p.parse_args(argv)

    from admbench.demo import DemoSettings, _world
    from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
    from admbench.preprocess.readers.kitti import open_kitti
    from admbench.store import open_store
    from admbench.synth import generate_kitti
    from admbench.synth.trajectory import MotionLimits
    from admbench.synth.world import WorldOptions

    s = DemoSettings()
    sequences = tuple(q.strip() for q in args.sequences.split(",") if q.strip())
    suffix = f"_{args.scene}" if args.scene else ""
    raw, store = args.out / f"raw{suffix}", args.out / f"kitti_test_long{suffix}.zarr"
    world = WorldOptions(scene=args.scene) if args.scene else _world(s.world)
    if not (raw / "odometry" / "dataset" / "poses").is_dir():
        generate_kitti(raw, sequences=sequences, frames=args.frames, first_drive=1 + len(s.kitti_train),
                       seed=s.seed, image_size=s.image_size, lidar_beams=s.lidar_beams,
                       lidar_columns=s.lidar_columns, motion=MotionLimits(stop_probability=0.0),
                       world=world, overwrite=True)
    if not store.exists():
        params = {"lidar": {"height": s.store_lidar_hw[0], "width": s.store_lidar_hw[1]},
                  "rgb": {"height": s.store_rgb_hw[0], "width": s.store_rgb_hw[1]}}
        run_preprocess(params, PreprocessRequest(open_kitti(raw / "odometry" / "dataset", raw_root=raw / "raw"),
                                                 store, workers=s.workers, progress=False))
    st = open_store(store)
    lengths = {q: round(path_length(st[q].read("pose")), 1) for q in sequences}
    print(json.dumps({"store": str(store), "frames": args.frames, "path_length_m": lengths}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
