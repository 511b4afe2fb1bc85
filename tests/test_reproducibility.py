"""What is bit-identical on every machine stays so: synthesis, preprocessing and evaluation give the same
bytes under other CPU kernel paths (emulated here with ATEN_CPU_CAPABILITY / ONEDNN_MAX_CPU_ISA, which make
PyTorch and oneDNN pick the kernels of an older or different CPU). Training is not on this list: its loss
moves in the 7th digit with the kernels (docs/conventions.md, "Reproducibility").

Each setting runs in its own process (the variables are read when torch loads), on the same small
synthetic KITTI-layout drive, the real KITTI 00 ground truth and the ORB-SLAM2 estimate of it."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SETTINGS = {"native": {}, "avx2": {"ATEN_CPU_CAPABILITY": "avx2"},
            "default": {"ATEN_CPU_CAPABILITY": "default", "ONEDNN_MAX_CPU_ISA": "SSE41"}}

SCRIPT = r"""
import hashlib, json, sys
from pathlib import Path
import torch  # loaded first, as in every admbench command, so the kernel settings apply
from admbench.cli.main import main
from admbench.eval.evaluate import evaluate
from admbench.eval.trajectory_io import read_kitti
from admbench.ownership import MARKER
from admbench.store import open_store
from admbench.synth import generate_kitti
from admbench.synth.trajectory import MotionLimits

work, fixtures = Path(sys.argv[1]), Path(sys.argv[2])
raw = work / "raw"
generate_kitti(raw, sequences=("00", "05"), frames=24, seed=7, image_size=(160, 48), lidar_beams=32,
               lidar_columns=384, motion=MotionLimits(stop_probability=0.0))
files = hashlib.sha256()
for path in sorted(p for p in raw.rglob("*") if p.is_file() and p.name != MARKER):
    files.update(str(path.relative_to(raw)).encode() + b"\0" + path.read_bytes())
store = work / "kitti.zarr"
assert main(["preprocess", "kitti", str(raw / "odometry" / "dataset"), "--raw", str(raw / "raw"), "-o", str(store),
             "--no-progress", "-j", "1", "--lidar-height", "32", "--lidar-width", "128",
             "--rgb-height", "32", "--rgb-width", "96"]) == 0
s = open_store(store)
content = {q: s[q].attrs["content_hash"] for q in s.sequences()}
gt, est = read_kitti(fixtures / "KITTI_00_gt.txt"), read_kitti(fixtures / "KITTI_00_ORB.txt")
res = evaluate({"00": est}, {"00": gt})
q = res.sequences["00"]
metrics = [q.ate_raw["rmse"], q.ate_aligned["rmse"], q.rpe["translation"]["rmse"], q.rpe["rotation"]["rmse"],
           res.pooled_drift.t_rel_percent, res.pooled_drift.r_rel_deg_per_100m, res.pooled_drift.count]
print(json.dumps({"capability": torch.backends.cpu.get_cpu_capability(), "raw_files": files.hexdigest(),
                  "store": content, "statistics": s.attrs.get("statistics"),
                  "metrics": [repr(float(v)) for v in metrics]}))
"""


@pytest.mark.slow
def test_synthesis_preprocessing_and_eval_are_identical_under_other_cpu_kernels(tmp_path, real_fixtures):
    outputs = {}
    for name in ("native", "default"):
        env = {k: v for k, v in os.environ.items() if k not in ("ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA")}
        env.update(SETTINGS[name])
        work = tmp_path / name
        work.mkdir()
        proc = subprocess.run([sys.executable, "-c", SCRIPT, str(work), str(real_fixtures / "evo_kitti00")],
                              env=env, capture_output=True, text=True, cwd=REPO, timeout=600)
        assert proc.returncode == 0, proc.stderr[-3000:]
        outputs[name] = json.loads(proc.stdout.strip().splitlines()[-1])
    native, other = outputs["native"], outputs["default"]
    assert other["capability"] == "DEFAULT" and native["capability"] != "DEFAULT"   # the emulation took effect
    assert len(native["store"]) == 2 and all(len(h) == 64 for h in native["store"].values())
    assert native["raw_files"] == other["raw_files"]          # every synthesised byte
    assert native["store"] == other["store"]                  # every stored array (content hashes)
    assert native["statistics"] == other["statistics"]        # normalisation statistics, to the last bit
    assert native["metrics"] == other["metrics"]              # ATE, ATE*, RPE, t_rel, r_rel, segments
