"""Measure the spread of the demo's learned results over training seeds and CPU kernel settings.

Training is not bit-identical across CPUs (ATen / oneDNN pick other kernels, the 7th digit of a loss
moves and a few epochs amplify it), so a learned number is only a claim as the range it takes over
seeds and machines. This script runs the demo's learned steps (pretrain, fine-tune, predict, routing
experiment, tables) once per (kernel setting, training seed) on the same synthetic data and stores,
which are bit-identical on every machine and are therefore built once and hard-linked into each
folder. Kernel settings emulate other machines on this one:

    native   (this CPU's own kernels)
    avx2     ATEN_CPU_CAPABILITY=avx2
    default  ATEN_CPU_CAPABILITY=default ONEDNN_MAX_CPU_ISA=SSE41
    onednn-sse41  ONEDNN_MAX_CPU_ISA=SSE41 (ATen keeps this CPU's kernels)

On a CPU without AVX-512, `avx2` is the native path (bit-identical results); `onednn-sse41` then
stands in for a third machine.

It writes OUT/<setting>-s<seed>/ (each a complete demo folder: `ADMBENCH_DEMO_OUT` may point at
one), OUT/spread.json (every run's headline figures and their ranges) and prints a Markdown table.

    .venv/bin/python scripts/demo_spread.py spread/ --seeds 0,1,2 --settings native,avx2,default
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from dataclasses import asdict  # noqa: E402

from admbench.demo import DemoSettings  # noqa: E402
from admbench.demo_claims import figures_of as headline  # noqa: E402

SETTINGS = {
    "native": {},
    "avx2": {"ATEN_CPU_CAPABILITY": "avx2"},
    "default": {"ATEN_CPU_CAPABILITY": "default", "ONEDNN_MAX_CPU_ISA": "SSE41"},
    "onednn-sse41": {"ONEDNN_MAX_CPU_ISA": "SSE41"},
}
#: What the learned steps read from a finished demo folder (bit-identical on every machine).
SHARED = ("raw", "stores", "steps/synth_carla.json", "steps/synth_kitti.json", "predictions/kiss_icp_kitti",
          "predictions/kiss_icp_carla")

RUN = """
import json, sys
from pathlib import Path
from admbench.demo import DemoSettings, run_demo
out, seed = Path(sys.argv[1]), int(sys.argv[2])
run_demo(out, DemoSettings(train_seed=seed), log=lambda line: print(line, flush=True))
"""


def prepare(folder: Path, base: Path) -> None:
    """Hard-link the shared, machine-independent inputs of a finished demo folder into a new one, with the
    times the base recorded for making them (a reused step keeps the time of the run that did it)."""
    timings = folder / "steps" / "timings.json"
    shared = {k: v for k, v in json.loads((base / "steps" / "timings.json").read_text()).items()
              if k in ("synth_carla_s", "synth_kitti_s", "preprocess_s")}
    if timings.is_file():
        shared = {**json.loads(timings.read_text()), **shared}
    timings.parent.mkdir(parents=True, exist_ok=True)
    timings.write_text(json.dumps(shared, indent=2))
    for rel in SHARED:
        src, dst = base / rel, folder / rel
        if dst.exists() or not src.exists():
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        if src.is_dir():
            shutil.copytree(src, dst, copy_function=os.link)
        else:
            os.link(src, dst)


def machine() -> dict[str, str | int]:
    """Where the spread was measured: CPU model, cores, torch and its native kernel path."""
    import platform

    import torch

    model = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                  if line.startswith("model name")), platform.processor()) if Path("/proc/cpuinfo").is_file() else ""
    return {"cpu": model, "cores": os.cpu_count() or 0, "torch": torch.__version__,
            "native_kernels": torch.backends.cpu.get_cpu_capability(), "threads": torch.get_num_threads()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--settings", default="native,avx2,default")
    ap.add_argument("--base", type=Path, default=None,
                    help="A finished demo folder whose shared data and stores every run reuses "
                         "(default: the first run).")
    ap.add_argument("--package", action="store_true",
                    help="Also write the record to admbench/eval/data/demo_spread.json "
                         "(what the demo's summary cites).")
    ap.add_argument("--accept-current-code", action="store_true",
                    help="Package runs measured with other code under the current code's fingerprint (only after "
                         "checking that the changes since are behaviour-neutral, e.g. messages and help text); "
                         "each run keeps its own fingerprint in the record.")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    settings = args.settings.split(",")
    args.out.mkdir(parents=True, exist_ok=True)
    record_path = args.out / "spread.json"
    record = json.loads(record_path.read_text()) if record_path.is_file() else {"runs": {}}
    base = args.base
    for seed in seeds:
        for name in settings:
            key = f"{name}-s{seed}"
            folder = args.out / key
            if base is not None:
                prepare(folder, base)
            if not (folder / "summary.json").is_file():
                t0 = time.perf_counter()
                env = {**os.environ, **SETTINGS[name]}
                subprocess.run([sys.executable, "-c", RUN, str(folder), str(seed)], env=env, check=True)
                print(f"[spread] {key}: {time.perf_counter() - t0:.0f} s", flush=True)
            base = base or folder
            summary = json.loads((folder / "summary.json").read_text())
            record["machine"] = machine()
            record["demo_settings"] = asdict(DemoSettings())
            record["runs"][key] = {"setting": name, "env": SETTINGS[name], "seed": seed, **headline(summary)}
            if summary.get("code_fingerprint"):
                record["runs"][key]["code_fingerprint"] = summary["code_fingerprint"]
            figures = [k for k in next(iter(record["runs"].values()))
                       if k not in ("setting", "env", "seed", "code_fingerprint")]
            record["range"] = {f: [min(r[f] for r in record["runs"].values()),
                                   max(r[f] for r in record["runs"].values())] for f in figures}
            record_path.write_text(json.dumps(record, indent=2))
    if args.package:
        from admbench.demo_claims import code_fingerprint

        # the code every run was measured with (each run's summary records it; a run without one was measured
        # by the code that packages it: the script refuses to package runs of different code)
        current = code_fingerprint()
        prints = {r.get("code_fingerprint") or current for r in record["runs"].values()}
        if prints != {current} and not args.accept_current_code:
            raise SystemExit(f"the runs were measured with other code than this ({sorted(prints)} vs {current}): "
                             "rerun them, or pass --accept-current-code after checking the changes are neutral")
        record["code_fingerprint"] = current
        packaged = Path(__file__).resolve().parents[1] / "admbench" / "eval" / "data" / "demo_spread.json"
        packaged.write_text(json.dumps(record, indent=2) + "\n")
    runs = record["runs"]
    figures = list(record["range"])
    print("| figure | " + " | ".join(runs) + " | range |")
    print("|---|" + "---|" * (len(runs) + 1))
    for f in figures:
        lo, hi = record["range"][f]
        print(f"| {f} | " + " | ".join(f"{r[f]:.3f}" for r in runs.values()) + f" | {lo:.3f} – {hi:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
