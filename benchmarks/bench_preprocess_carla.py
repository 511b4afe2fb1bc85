"""CARLA-Loc preprocessing speed: frames/s with 1 and 2 workers, and radar BEV time per frame.

Data: `admbench.synth.generate_carla_loc` when it is available (``--source synth``), else the small
fake tree of the reader tests (``--source fake``). Baselines run in the same process: 1 worker for
the 2-worker run, a per-detection Python loop for the vectorised radar BEV.

    .venv/bin/python benchmarks/bench_preprocess_carla.py [--source fake|synth] [--frames 60]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def _make_raw(source: str, out: Path, frames: int) -> Path:
    if source == "synth":
        from admbench.synth import generate_carla_loc

        generate_carla_loc(out, towns=["Town01"], weathers=["ClearNoon"], dynamics=["static"], frames=frames,
                           shadows=False)
        return out
    sys.path.insert(0, str(REPO / "tests" / "preprocess"))
    from carla_fake_town import make_fake_carla

    return make_fake_carla(out, towns=("Town01",), weathers=("ClearNoon",), n_frames=frames, channels=32)


def _naive_bev(det: np.ndarray, p) -> np.ndarray:
    hb, wb = p.shape
    cnt, hsum, vsum = np.zeros((hb, wb)), np.zeros((hb, wb)), np.zeros((hb, wb))
    for v, az, alt, d in det.astype(np.float64):
        x, y, z = d * np.cos(alt) * np.cos(az), d * np.cos(alt) * np.sin(az), d * np.sin(alt)
        r, c = int(np.floor((x - p.x_min) / p.resolution)), int(np.floor((y - p.y_min) / p.resolution))
        if 0 <= r < hb and 0 <= c < wb:
            cnt[r, c] += 1
            hsum[r, c] += z
            vsum[r, c] += v
    occ = cnt > 0
    hsum[occ] /= cnt[occ]
    vsum[occ] /= cnt[occ]
    return np.stack([np.log1p(cnt), hsum, vsum]).astype(np.float16)


def bench_radar(n_det: int, reps: int) -> None:
    from admbench.preprocess.transforms.radar import RadarBEVParams, radar_bev

    rng = np.random.default_rng(0)
    det = np.stack([rng.normal(-5, 1, n_det), rng.uniform(-0.26, 0.26, n_det), rng.uniform(-0.26, 0.26, n_det),
                    rng.uniform(1, 100, n_det)], axis=1).astype(np.float32)
    p = RadarBEVParams()
    np.testing.assert_allclose(radar_bev(det, p).astype(np.float32), _naive_bev(det, p).astype(np.float32),
                               atol=2e-2)
    t = time.perf_counter()
    for _ in range(reps):
        radar_bev(det, p)
    fast = (time.perf_counter() - t) / reps
    t = time.perf_counter()
    for _ in range(max(reps // 20, 3)):
        _naive_bev(det, p)
    slow = (time.perf_counter() - t) / max(reps // 20, 3)
    print(f"radar BEV, {n_det} detections: {fast * 1e6:.0f} us/frame (python loop baseline "
          f"{slow * 1e6:.0f} us/frame, speed-up x{slow / fast:.1f})")


def bench_one(raw: Path, engine: str, workers: int) -> None:
    from engine_bench import compare_engines

    from admbench.preprocess.readers.carla_loc import open_carla_loc

    spec = open_carla_loc(raw)
    params = {"lidar": spec.attrs["lidar_projection"]}
    compare_engines(lambda: open_carla_loc(raw), params,
                    f"CARLA-Loc (lidar {params['lidar']['height']}x{params['lidar']['width']}, rgb, imu, radar)",
                    [(engine, workers)])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--source", choices=("fake", "synth"), default=None)
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--engines", default="local1,local2,dask1,dask2", help="subset, e.g. local1,local2")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    ap.add_argument("--raw", help=argparse.SUPPRESS)
    args = ap.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    source = args.source
    if source is None:
        try:
            from admbench.synth import generate_carla_loc  # noqa: F401

            source = "synth"
        except ImportError:
            source = "fake"
    if args.one:  # one configuration in this interpreter, on raw data made by the parent
        engine, workers = args.one.split(":")
        bench_one(Path(args.raw), engine, int(workers))
        return
    from engine_bench import run_isolated

    with tempfile.TemporaryDirectory() as tmp:
        raw = _make_raw(source, Path(tmp) / "raw", args.frames)
        print(f"data: {source}")
        configs = [(c.rstrip("0123456789"), int(c[len(c.rstrip("0123456789")):])) for c in args.engines.split(",")]
        run_isolated(__file__, configs, ["--raw", str(raw)])
    for n_det in (150, 1500):
        bench_radar(n_det, 2000)


if __name__ == "__main__":
    main()
