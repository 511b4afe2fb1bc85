"""KISS-ICP on synthetic KITTI-layout drives: is scan matching well posed in the generated streets?

A classical LiDAR odometry row in a table is only fair if the synthetic world lets a scan matcher work:
on real KITTI 00-10 KISS-ICP drifts ~0.5 % t_rel. This generates drives (seed x sequence name x frames,
the demo's sensor settings), runs `admbench baseline kiss-icp` on each and prints t_rel, r_rel and ATE,
the worst case and, with --plain, the same drives in the street without detail (WorldOptions.plain())
as the baseline it improves on.

    .venv/bin/python benchmarks/bench_kiss_worlds.py --seeds 1,2,3,4,5 --sequences 03,11 --frames 100,300
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def kiss_drift(root: Path, seq: str, out: Path) -> dict:
    from admbench.cli.main import main
    from admbench.eval import evaluate, load_ground_truth, load_predictions

    if main(["baseline", "kiss-icp", str(root), "-o", str(out), "--sequences", seq, "--no-progress"]) != 0:
        raise SystemExit(f"KISS-ICP failed on {root} {seq}")
    s = evaluate(load_predictions(out / "trajectories", [seq]), load_ground_truth(root / "poses")).sequences[seq]
    return {"t_rel": s.drift.t_rel_percent, "r_rel": s.drift.r_rel_deg_per_100m, "ate": s.ate_raw["rmse"],
            "segments": s.drift.count}


def main() -> int:
    from admbench.synth import generate_kitti
    from admbench.synth.world import WorldOptions

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1,2,3,4,5")
    ap.add_argument("--sequences", default="03,11")
    ap.add_argument("--frames", default="100,300", help="comma list; drives cycle through it")
    ap.add_argument("--plain", action="store_true", help="also run each drive in the plain street")
    args = ap.parse_args()
    frames = [int(f) for f in args.frames.split(",")]
    worlds = [("street", WorldOptions())] + ([("plain", WorldOptions.plain())] if args.plain else [])
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        i = 0
        for seed in (int(s) for s in args.seeds.split(",")):
            for seq in args.sequences.split(","):
                n = frames[i % len(frames)]
                i += 1
                for name, world in worlds:
                    raw = Path(tmp) / f"{name}-{seed}-{seq}"
                    t0 = time.perf_counter()
                    generate_kitti(raw, sequences=(seq,), frames=n, seed=seed, world=world)
                    synth_s = time.perf_counter() - t0
                    r = kiss_drift(raw / "odometry" / "dataset", seq, Path(tmp) / f"kiss-{name}-{seed}-{seq}")
                    rows.append({"world": name, "seed": seed, "seq": seq, "frames": n, "synth_s": synth_s, **r})
                    print(f"{name:6s} seed {seed} seq {seq} {n:3d} frames: t_rel {r['t_rel']:6.2f} %  "
                          f"r_rel {r['r_rel']:6.2f} deg/100m  ATE {r['ate']:6.2f} m  ({r['segments']} segments, "
                          f"synth {synth_s:.0f} s)", flush=True)
    for name, _ in worlds:
        mine = [r for r in rows if r["world"] == name and r["segments"] > 0]
        worst = max(mine, key=lambda r: r["t_rel"])
        print(f"{name}: {len(mine)} drives with 100 m segments, worst t_rel {worst['t_rel']:.2f} % "
              f"(seed {worst['seed']} seq {worst['seq']}), mean {sum(r['t_rel'] for r in mine) / len(mine):.2f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
