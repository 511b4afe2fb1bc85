"""Training throughput: data loader alone vs the model's consumption, tiny vs paper config, predict frames/s.

Builds a small synthetic KITTI-layout store (the demo's resolution: LiDAR 32x256, RGB 64x192), then measures
in one process: windows/s the loader delivers (0 and 2 workers), training samples/s of the tiny and paper
configurations (LVIO, batch 4, T = 10), and whole-sequence prediction frames/s. The loader must outpace the
model (ratio > 1).

    .venv/bin/python benchmarks/bench_train.py [--steps 6]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch
from torch.utils.data import DataLoader


def build_store(root: Path) -> Path:
    from admbench.preprocess.base import open_dataset
    from admbench.preprocess.pipeline import run_preprocess
    from admbench.synth import generate_kitti

    raw = root / "raw"
    generate_kitti(raw, sequences=("00",), frames=120, seed=0, image_size=(310, 94), lidar_beams=32,
                   lidar_columns=512)
    store = root / "kitti.zarr"
    run_preprocess(open_dataset("kitti", raw / "odometry" / "dataset", raw_root=raw / "raw"), store,
                   {"lidar": {"height": 32, "width": 256}, "rgb": {"height": 64, "width": 192}}, workers=2,
                   progress=False)
    return store


def loader_rate(data, workers: int, batches: int) -> float:
    loader = DataLoader(data, batch_size=4, shuffle=True, num_workers=workers, drop_last=True,
                        generator=torch.Generator().manual_seed(0))
    it = iter(loader)
    next(it)  # worker start-up is not throughput
    t0 = time.perf_counter()
    n = 0
    for _ in range(batches):
        n += next(it)["target"].shape[0]
    return n / (time.perf_counter() - t0)


def train_rate(config: str, data, steps: int) -> tuple[float, int]:
    from admbench.config import load_config
    from admbench.models.build import model_from_config
    from admbench.train.trainer import to_model_batch

    cfg = load_config(config, ["model.sensors=LVIO"])
    torch.manual_seed(0)
    model, loss_fn = model_from_config(cfg)
    opt = torch.optim.AdamW(list(model.parameters()) + list(loss_fn.parameters()), lr=1e-3)
    batch = next(iter(DataLoader(data, batch_size=4)))
    inputs, target = to_model_batch(batch, torch.device("cpu"))
    times = []
    for _ in range(steps):
        t0 = time.perf_counter()
        loss = loss_fn(model(inputs), target)["total"]
        opt.zero_grad()
        loss.backward()
        opt.step()
        times.append(time.perf_counter() - t0)
    times = sorted(times[1:])  # first step warms up allocators
    return 4 / times[len(times) // 2], sum(p.numel() for p in model.parameters())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=6)
    args = ap.parse_args()
    from admbench.models.build import build_model
    from admbench.train.data import WindowDataset
    from admbench.train.predict import predict_sequence

    with tempfile.TemporaryDirectory() as tmp:
        store = build_store(Path(tmp))
        data = WindowDataset([store], ["lidar", "rgb", "imu"], window=10)
        print(f"store: {store.name}, {len(data)} windows of T=10 (LiDAR 32x256, RGB 64x192), torch threads "
              f"{torch.get_num_threads()}")
        rates = {w: loader_rate(data, w, batches=20) for w in (0, 2)}
        for w, r in rates.items():
            print(f"data loader, {w} workers: {r:8.1f} windows/s")
        tiny, n_tiny = train_rate("tiny", data, args.steps)
        paper, n_paper = train_rate("paper", data, max(3, args.steps // 2))
        print(f"training tiny  LVIO ({n_tiny / 1e6:.2f} M params): {tiny:8.2f} samples/s")
        print(f"training paper LVIO ({n_paper / 1e6:.2f} M params): {paper:8.2f} samples/s")
        best = max(rates.values())
        print(f"loader / tiny model consumption:  {best / tiny:6.1f}x  (> 1: the loader is not the bottleneck)")
        print(f"loader / paper model consumption: {best / paper:6.1f}x")
        model, _, _ = build_model("tiny", ["model.sensors=LVIO"])
        pred = predict_sequence(model, data, 0, "00", window=10)
        print(f"predict tiny LVIO: {(len(pred.poses) - 1) / pred.seconds:8.1f} frames/s (window inference)")


if __name__ == "__main__":
    main()
