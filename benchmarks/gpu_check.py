"""Paper-config training throughput on a GPU: samples/s, peak memory, mamba-ssm vs pure PyTorch, projected hours.

Writes a synthetic four-sensor store at the paper's input resolution (LiDAR 64x1024, RGB 192x640, radar BEV
100x64), then for RLVIO and LVIO at fp32 and bf16 runs a fixed number of training steps through the trainer's
own pieces (loader with pinned memory and workers, `to_model_batch`, autocast, fp32 loss, scaler, AdamW) and
prints the median step time, samples/s, peak GPU memory, the step time with the mamba-ssm kernel off, and the
projected hours for 50 epochs of KITTI 00-10 (23,201 frames, stride 1). `--small --device cpu` runs the same
code at a toy size on a CPU (the check that the script itself works).

    python benchmarks/gpu_check.py --out gpu_check_out [--steps 20] [--small --device cpu]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np
import torch

KITTI_FRAMES = 23_201  #: KITTI odometry 00-10
EPOCHS = 50


def write_store(path: Path, frames: int, lidar_hw, rgb_hw, radar_hw, sequences=("a", "b")) -> Path:
    """A complete store with all four sensors (random images, a smooth drive, IMU matching it)."""
    from admbench.store import ArraySpec, StoreWriter

    writer = StoreWriter(path, dataset="gpu-check", params={}, shard_frames=16)
    arrays = [ArraySpec("time", (), "float64"), ArraySpec("pose", (4, 4), "float64"),
              ArraySpec("frame_valid", (), "bool"), ArraySpec("imu", (16, 6), "float32"),
              ArraySpec("imu_valid", (), "bool"), ArraySpec("lidar", (6, *lidar_hw), "float16", image=True),
              ArraySpec("rgb", (3, *rgb_hw), "uint8", image=True),
              ArraySpec("radar_bev", (3, *radar_hw), "float16", image=True)]
    rng = np.random.default_rng(0)
    for i, name in enumerate(sequences):
        poses = np.repeat(np.eye(4)[None], frames, axis=0)
        poses[:, 0, 3] = np.arange(frames) * 0.8
        poses[:, 1, 3] = np.sin(np.arange(frames) * 0.05 + i)
        writer.sequence(name, frames, arrays, {"split": "train"})
        for s in range(0, frames, 16):
            e = min(frames, s + 16)
            n = e - s
            writer.write_block(name, s, {
                "time": np.arange(s, e) * 0.1, "pose": poses[s:e], "frame_valid": np.ones(n, bool),
                "imu": rng.normal(0, 1, (n, 16, 6)).astype(np.float32), "imu_valid": np.ones(n, bool),
                "lidar": rng.normal(0, 1, (n, 6, *lidar_hw)).astype(np.float16),
                "rgb": rng.integers(0, 255, (n, 3, *rgb_hw), dtype=np.uint8),
                "radar_bev": rng.normal(0, 1, (n, 3, *radar_hw)).astype(np.float16)}, {"n": n})
    stats = {k: {"mean": [0.0] * c, "std": [1.0] * c} for k, c in (("imu", 6), ("lidar", 6), ("radar_bev", 3))}
    writer.finish({"statistics": stats}, {})
    return path


def measure(store: Path, config: str, sensors: str, precision: str, device: torch.device, steps: int,
            workers: int, overrides: list[str]) -> dict:
    """Median time of ``steps`` training steps (after 3 warm-up steps) of one configuration."""
    from torch.utils.data import DistributedSampler

    from admbench.config import load_sections
    from admbench.models.build import model_from_config
    from admbench.train.precision import autocast, grad_scaler, outputs_fp32
    from admbench.train.trainer import make_loader, make_optimizer, to_model_batch
    from admbench.windows.dataset import EpochIndexSampler
    from admbench.windows.from_config import make_dataset

    sections = load_sections(config, [f"model.sensors={sensors}", f"train.precision={precision}",
                                      f"train.num_workers={workers}"] + overrides)
    tcfg = sections.train
    data = make_dataset(sections, [store], None, augment=False)
    torch.manual_seed(0)
    model, loss_fn = model_from_config(sections)
    model.to(device).train()
    loss_fn.to(device)
    params = list(model.parameters()) + list(loss_fn.parameters())
    opt, scaler = make_optimizer(params, tcfg), grad_scaler(device, precision)
    sampler = EpochIndexSampler(DistributedSampler(data, num_replicas=1, rank=0, shuffle=True, seed=0))
    loader = make_loader(data, sampler, tcfg.batch_size, tcfg, device)
    cuda = device.type == "cuda"
    if cuda:
        torch.cuda.reset_peak_memory_stats(device)
    times, it, epoch = [], iter(loader), 0
    for i in range(steps + 3):
        try:
            batch = next(it)
        except StopIteration:
            epoch += 1
            sampler.set_epoch(epoch)
            it = iter(loader)
            batch = next(it)
        if cuda:
            torch.cuda.synchronize(device)
        t0 = time.perf_counter()
        inputs, target = to_model_batch(batch, device)
        with autocast(device, precision):
            out = model(inputs)
        loss = loss_fn(outputs_fp32(out), target)["total"]
        opt.zero_grad(set_to_none=True)
        scaler.scale(loss).backward()
        scaler.step(opt)
        scaler.update()
        if cuda:
            torch.cuda.synchronize(device)
        if i >= 3:
            times.append(time.perf_counter() - t0)
        assert torch.isfinite(loss), f"{sensors} {precision}: loss {loss.item()}"
    step = statistics.median(times)
    rate = tcfg.batch_size / step
    paths = {m.last_path for m in model.modules() if hasattr(m, "last_path")}
    return {"config": config, "sensors": sensors, "precision": precision, "device": str(device),
            "params_M": round(sum(p.numel() for p in model.parameters()) / 1e6, 2), "step_s": round(step, 4),
            "samples_per_s": round(rate, 2), "mamba_path": ",".join(sorted(paths)),
            "peak_gpu_mem_GiB": round(torch.cuda.max_memory_allocated(device) / 2**30, 2) if cuda else None,
            "projected_hours_50_epochs_kitti": round(EPOCHS * KITTI_FRAMES / rate / 3600, 1)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=Path("gpu_check_out"))
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--workers", type=int, default=4)
    ap.add_argument("--device", default="cuda")
    ap.add_argument("--small", action="store_true", help="toy resolution and the tiny config (CPU smoke run)")
    args = ap.parse_args()
    from admbench.train.device import resolve_device

    device = resolve_device(args.device)
    args.out.mkdir(parents=True, exist_ok=True)
    store = args.out / "synthetic.zarr"
    if args.small:
        hw, config = ((8, 64), (32, 64), (20, 16)), "tiny"
    else:
        hw, config = ((64, 1024), (192, 640), (100, 64)), "paper"
    if not store.exists():
        t0 = time.perf_counter()
        write_store(store, 48 if args.small else 80, *hw)
        print(f"synthetic store {store}: lidar {hw[0]}, rgb {hw[1]}, radar {hw[2]} "
              f"({time.perf_counter() - t0:.1f} s)", flush=True)
    if device.type == "cuda":
        print(f"device: {torch.cuda.get_device_name(device)}, torch {torch.__version__}, "
              "mamba-ssm importable: "
              f"{__import__('admbench.models.temporal').models.temporal.fused_kernel_available()}")
    rows = []
    for sensors in ("RLVIO", "LVIO"):
        for precision in ("fp32", "bf16"):
            row = measure(store, config, sensors, precision, device, args.steps, args.workers, [])
            rows.append(row)
            print(json.dumps(row), flush=True)
    pure = measure(store, config, "LVIO", "fp32", device, args.steps, args.workers, ["model.mamba_fused='off'"])
    rows.append({**pure, "note": "mamba_fused=off (pure PyTorch scan)"})
    fused = next(r for r in rows if r["sensors"] == "LVIO" and r["precision"] == "fp32")
    print(json.dumps(rows[-1]))
    print(f"LVIO fp32 step: {fused['step_s']:.4f} s with path {fused['mamba_path']}, {pure['step_s']:.4f} s pure "
          f"PyTorch ({pure['step_s'] / fused['step_s']:.2f}x)")
    (args.out / "gpu_check.json").write_text(json.dumps(rows, indent=2))
    print(f"results: {args.out / 'gpu_check.json'}")


if __name__ == "__main__":
    main()
