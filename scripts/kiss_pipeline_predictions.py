"""Run KISS-ICP's own command, `kiss_icp_pipeline`, on every folder of an `admbench benchmark export`, as a user of
any KITTI tool would, and lay its trajectories out for `admbench benchmark robustness --predictions`:

    .venv/bin/python scripts/kiss_pipeline_predictions.py EXPORT PREDS [--jobs 2]
    admbench benchmark robustness --store STORE ... --predictions kiss-icp-pipeline:LO=PREDS

Each sequence's `velodyne/` folder is read by the pipeline's generic loader (KITTI .bin; no KITTI scan
correction); its LiDAR poses are mapped into the ground truth's cam0 frame with the folder's `calib.txt` `Tr`
and first ground-truth pose (T_w_cam0(k) = T_w_cam0(0) Tr P_lidar(k) Tr^-1), the way KITTI's devkit expects
odometry results. A folder whose trajectories are there is skipped (the script resumes).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np


def calib_tr(calib: Path) -> np.ndarray:
    """The 4x4 velodyne -> cam0 transform of a calib.txt, read by the KITTI reader's own parser."""
    from admbench.preprocess.readers.kitti import read_calib

    t = np.eye(4)
    t[:3] = read_calib(calib)["Tr"]
    return t


def one(export: Path, preds: Path, rel: str, seq: str) -> str:
    from admbench.baseline.kiss import to_body_frame
    from admbench.eval.trajectory_io import write_kitti

    target = preds / rel / f"{seq}.txt"
    if target.is_file():
        return f"{rel}/{seq}: kept"
    root = export / rel / "dataset"
    exe = Path(sys.executable).with_name("kiss_icp_pipeline")
    with tempfile.TemporaryDirectory(prefix="kiss-pipeline-") as work:
        subprocess.run([str(exe), str(root / "sequences" / seq / "velodyne")], cwd=work, check=True,
                       capture_output=True)
        (found,) = list(Path(work, "results").glob("2*/velodyne_poses_kitti.txt"))
        rows = np.loadtxt(found).reshape(-1, 3, 4)
    lidar = np.tile(np.eye(4), (len(rows), 1, 1))
    lidar[:, :3, :] = rows
    first = np.eye(4)
    first[:3] = np.loadtxt(root / "poses" / f"{seq}.txt", max_rows=1).reshape(3, 4)
    target.parent.mkdir(parents=True, exist_ok=True)
    write_kitti(target, to_body_frame(lidar, calib_tr(root / "sequences" / seq / "calib.txt"), first))
    return f"{rel}/{seq}: {len(rows)} poses"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("export", type=Path)
    p.add_argument("preds", type=Path)
    p.add_argument("--jobs", type=int, default=1)
    args = p.parse_args(argv)
    index = json.loads((args.export / "export.json").read_text())
    work = [(rel, q) for rel in index["folders"] for q in index["sequences"]]
    with ThreadPoolExecutor(max(1, args.jobs)) as pool:
        for i, line in enumerate(pool.map(lambda w: one(args.export, args.preds, *w), work), 1):
            print(f"[{i}/{len(work)}] {line}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
