"""Training throughput: data loader alone vs the model's consumption, tiny vs paper config, fp32 vs bf16.

Builds a small synthetic KITTI-layout store (the demo's resolution: LiDAR 32x256, RGB 64x192), then measures
in one process: windows/s the loader delivers (0, 2 and 4 workers), training samples/s of the tiny and paper
configurations as LVIO and RLVIO (batch 4, T = 10; RLVIO gets a random 100x64 radar BEV beside the store's
streams) at fp32 and bf16 autocast, optionally `torch.compile` against eager (`--compile`), and
whole-sequence prediction frames/s. The loader must outpace the model (ratio > 1). GPU numbers:
benchmarks/gpu_check.sh.

    .venv/bin/python benchmarks/bench_train.py [--steps 6] [--paper-steps 2] [--compile]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch
from torch.utils.data import DataLoader


def build_store(root: Path) -> Path:
    from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
    from admbench.preprocess.readers.kitti import open_kitti
    from admbench.synth import generate_kitti

    raw = root / "raw"
    generate_kitti(raw, sequences=("00",), frames=120, seed=0, image_size=(310, 94), lidar_beams=32,
                   lidar_columns=512)
    store = root / "kitti.zarr"
    run_preprocess({"lidar": {"height": 32, "width": 256}, "rgb": {"height": 64, "width": 192}},
                   PreprocessRequest(open_kitti(raw / "odometry" / "dataset", raw_root=raw / "raw"),
                                     store, workers=2, progress=False))
    return store


def loader_rate(data, workers: int, batches: int) -> float:
    extra = {"persistent_workers": True, "prefetch_factor": 2} if workers else {}
    loader = DataLoader(data, batch_size=4, shuffle=True, num_workers=workers, drop_last=True,
                        generator=torch.Generator().manual_seed(0), **extra)
    it = iter(loader)
    next(it)  # worker start-up is not throughput
    t0 = time.perf_counter()
    n = 0
    for _ in range(batches):
        n += next(it)["target"].shape[0]
    return n / (time.perf_counter() - t0)


def model_batch(data, sensors: str):
    """One batch of 4 windows from the store; RLVIO adds a random radar BEV (the KITTI layout has no radar)."""
    from admbench.train.trainer import to_model_batch

    batch = next(iter(DataLoader(data, batch_size=4)))
    inputs, target = to_model_batch(batch, torch.device("cpu"))
    if sensors == "RLVIO":
        b, t1 = inputs["lidar"].shape[:2]
        inputs["radar"] = torch.randn(b, t1, 3, 100, 64, generator=torch.Generator().manual_seed(0))
        inputs["valid"]["radar"] = torch.ones(b, t1 - 1, dtype=torch.bool)
    return inputs, target


def train_rate(config: str, data, steps: int, sensors: str = "LVIO", precision: str = "fp32",
               compile_model: bool = False) -> tuple[float, int]:
    """Median samples/s of training steps (the first, warm-up / compilation, step excluded)."""
    from admbench.config import load_sections
    from admbench.models.build import model_from_config
    from admbench.train.precision import autocast, outputs_fp32

    sections = load_sections(config, [f"model.sensors={sensors}"])
    torch.manual_seed(0)
    model, loss_fn = model_from_config(sections)
    opt = torch.optim.AdamW(list(model.parameters()) + list(loss_fn.parameters()), lr=1e-3)
    inputs, target = model_batch(data, sensors)
    run = torch.compile(model) if compile_model else model
    cpu = torch.device("cpu")
    times = []
    for _ in range(steps + 1):
        t0 = time.perf_counter()
        with autocast(cpu, precision):
            out = run(inputs)
        loss = loss_fn(outputs_fp32(out), target)["total"]
        opt.zero_grad()
        loss.backward()
        opt.step()
        times.append(time.perf_counter() - t0)
    times = sorted(times[1:])  # first step warms up allocators (and compiles)
    return 4 / times[len(times) // 2], sum(p.numel() for p in model.parameters())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=6, help="timed steps of the tiny config")
    ap.add_argument("--paper-steps", type=int, default=2, help="timed steps of the paper config (slow on a CPU)")
    ap.add_argument("--compile", action="store_true", help="also time torch.compile against eager (tiny LVIO)")
    ap.add_argument("--configs", default="tiny,paper", help="comma-separated configs to time")
    ap.add_argument("--precisions", default="fp32,bf16", help="comma-separated precisions to time")
    args = ap.parse_args()
    from admbench.models.build import build_model
    from admbench.predict.stitch import predict_sequence
    from admbench.windows.dataset import WindowDataset

    with tempfile.TemporaryDirectory() as tmp:
        store = build_store(Path(tmp))
        data = WindowDataset([store], ["lidar", "rgb", "imu"], window=10)
        print(f"store: {store.name}, {len(data)} windows of T=10 (LiDAR 32x256, RGB 64x192), torch threads "
              f"{torch.get_num_threads()}")
        rates = {w: loader_rate(data, w, batches=20) for w in (0, 2, 4)}
        for w, r in rates.items():
            print(f"data loader, {w} workers: {r:8.1f} windows/s")
        best = max(rates.values())
        results = {}
        configs, precisions = args.configs.split(","), args.precisions.split(",")
        if args.compile:
            eager, _ = train_rate("tiny", data, args.steps, "LVIO", "fp32")
            compiled, _ = train_rate("tiny", data, args.steps, "LVIO", "fp32", compile_model=True)
            print(f"torch.compile tiny LVIO: {compiled:8.2f} samples/s vs eager {eager:8.2f} "
                  f"({compiled / eager:5.2f}x)", flush=True)
        for config, steps in (("tiny", args.steps), ("paper", args.paper_steps)):
            if config not in configs:
                continue
            for sensors in ("LVIO", "RLVIO"):
                for precision in precisions:
                    rate, n = train_rate(config, data, steps, sensors, precision)
                    results[config, sensors, precision] = rate
                    print(f"training {config:5s} {sensors:5s} {precision} ({n / 1e6:5.2f} M params): {rate:8.2f} "
                          f"samples/s   loader/model {best / rate:6.1f}x", flush=True)
        for (config, sensors, precision), rate in results.items():
            if precision == "bf16" and (config, sensors, "fp32") in results:
                print(f"bf16 / fp32 samples/s, {config} {sensors}: {rate / results[config, sensors, 'fp32']:5.2f}x")
        model, _, _ = build_model("tiny", ["model.sensors=LVIO"])
        pred = predict_sequence(model, data, 0, "00", window=10)
        print(f"predict tiny LVIO: {(len(pred.poses) - 1) / pred.seconds:8.1f} frames/s (window inference)")


if __name__ == "__main__":
    main()
