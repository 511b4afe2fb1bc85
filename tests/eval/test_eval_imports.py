"""`admbench eval` on KITTI files imports only what scoring needs: no torch, matplotlib, open3d, zarr or dask
(nor scipy / evo, whose numbers the numpy path reproduces), and no other stage's command module.

Each of those costs `admbench eval` a large part of its run (`benchmarks/bench_eval_cli.py`); this is a
property of the imports, not a timing, so it holds on a busy machine too."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

from admbench.cli.main import STAGES

#: Top-level packages `admbench eval` must not import for KITTI-format files.
FORBIDDEN = ("torch", "matplotlib", "open3d", "zarr", "dask", "scipy", "evo")

SCRIPT = """
import json, sys
from admbench.cli.main import main
code = main(["eval", sys.argv[1], "--gt", sys.argv[2]])
print(json.dumps({"code": code, "modules": sorted(sys.modules)}))
"""


def test_eval_imports_no_heavy_library_and_no_other_command(real_fixtures, tmp_path):
    folder = real_fixtures / "evo_kitti00"
    (tmp_path / "gt").mkdir()
    (tmp_path / "pred").mkdir()
    shutil.copy(folder / "KITTI_00_gt.txt", tmp_path / "gt" / "00.txt")
    shutil.copy(folder / "KITTI_00_ORB.txt", tmp_path / "pred" / "00.txt")
    proc = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path / "pred"), str(tmp_path / "gt")],
                          capture_output=True, text=True, check=True)
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["code"] == 0, proc.stderr
    modules = report["modules"]
    heavy = sorted({m.split(".")[0] for m in modules} & set(FORBIDDEN))
    assert not heavy, f"admbench eval imported {', '.join(heavy)}"
    others = sorted(f"admbench.cli.{stage}" for stage in STAGES if stage != "eval")
    assert not set(others) & set(modules), sorted(set(others) & set(modules))
