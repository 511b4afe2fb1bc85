"""`admbench eval` (ATE raw + aligned, RPE, KITTI drift) vs `evo_ape kitti` (ATE only) on KITTI 00, whole process.

Both run as subprocesses on the same files (the real ORB-SLAM2 estimate, 4541 poses), alternately, after
one untimed warm-up each; the script prints each command's median wall time, the ratio eval / evo_ape
(target <= 1.0), the import time of `admbench.eval`, and checks that both print the same raw ATE. Run:
    .venv/bin/python benchmarks/bench_eval_cli.py [--pairs 5] [FIXTURES_DIR]
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BIN = Path(sys.executable).parent


def _wall(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    elapsed = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
    return elapsed


def _import_ms(module: str, repeat: int) -> float:
    """Median in-process time of `import module` in a fresh interpreter (ms)."""
    code = f"import time; t = time.perf_counter(); import {module}; print(time.perf_counter() - t)"
    return 1e3 * statistics.median(float(subprocess.run([sys.executable, "-c", code], capture_output=True,
                                                        text=True, check=True).stdout) for _ in range(repeat))


def _same_ate(eval_cmd: list[str], evo_cmd: list[str], work: Path) -> tuple[float, float]:
    """Raw ATE RMSE as `admbench eval --json` writes it and as `evo_ape` prints it (untimed runs)."""
    subprocess.run([*eval_cmd, "--json", str(work / "r.json")], capture_output=True, check=True)
    ours = json.loads((work / "r.json").read_text())["sequences"]["00"]["ate_raw"]["rmse"]
    printed = subprocess.run(evo_cmd, capture_output=True, text=True, check=True).stdout
    theirs = float(next(line.split()[1] for line in printed.splitlines() if line.strip().startswith("rmse")))
    return ours, theirs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fixtures", nargs="?", type=Path,
                        default=Path(__file__).resolve().parents[1] / "tests" / "data")
    parser.add_argument("--pairs", type=int, default=5, help="timed (eval, evo_ape) pairs")
    args = parser.parse_args()
    folder = args.fixtures / "evo_kitti00"
    gt_file, est_file = folder / "KITTI_00_gt.txt", folder / "KITTI_00_ORB.txt"
    work = Path(tempfile.mkdtemp(prefix="admbench-bench-eval-"))
    try:
        (work / "gt").mkdir()
        (work / "pred").mkdir()
        shutil.copy(gt_file, work / "gt" / "00.txt")          # eval scores folders: one file per sequence
        shutil.copy(est_file, work / "pred" / "00.txt")
        eval_cmd = [str(BIN / "admbench"), "eval", str(work / "pred"), "--gt", str(work / "gt")]
        evo_cmd = [str(BIN / "evo_ape"), "kitti", str(gt_file), str(est_file)]
        ours, theirs = _same_ate(eval_cmd, evo_cmd, work)     # also the warm-up of both
        times: dict[str, list[float]] = {"eval": [], "evo_ape": []}
        for _ in range(args.pairs):
            times["eval"].append(_wall(eval_cmd))
            times["evo_ape"].append(_wall(evo_cmd))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    t_eval, t_evo = statistics.median(times["eval"]), statistics.median(times["evo_ape"])
    ratio = t_eval / t_evo
    print(f"KITTI 00 (4541 poses), whole process, median of {args.pairs} alternating pairs")
    print(f"  admbench eval PRED --gt GT (ATE raw+se3, RPE, drift): {1e3 * t_eval:7.0f} ms")
    print(f"  evo_ape kitti GT EST (ATE only):                      {1e3 * t_evo:7.0f} ms")
    print(f"  ratio eval / evo_ape: {ratio:.2f}   target <= 1.0: {'met' if ratio <= 1.0 else 'NOT met'}")
    print(f"  import admbench.eval: {_import_ms('admbench.eval', 5):.0f} ms (median of 5 fresh interpreters)")
    print(f"  raw ATE RMSE: admbench {ours:.6f} m, evo_ape {theirs:.6f} m "
          f"({'equal' if f'{ours:.6f}' == f'{theirs:.6f}' else 'DIFFERENT'} as printed)")


if __name__ == "__main__":
    main()
