"""ADM-Fusion speed on this machine: training step time and inference frames/s, window vs streaming.

    .venv/bin/python benchmarks/bench_model.py [--reps N] [--device cpu|cuda]

Input resolution is the reduced CPU-demo one (lidar 32x256, rgb 64x192, radar 64x64, IMU 16x6),
stated in the output. "window" re-encodes the whole T-step window for each new frame; "streaming"
(StreamingADMFusion) encodes only the new frame and reruns temporal + fusion on cached features.
The paper reports 60-70 FPS on an RTX 3050 Ti (input resolution not stated there).
"""

from __future__ import annotations

import argparse
import logging
import statistics
import time

import torch

from admbench.geometry import torch_se3
from admbench.models import SENSOR_SETS, StreamingADMFusion, build_model, format_parameter_table, parameter_table

SIZES = {"lidar": (6, 32, 256), "rgb": (3, 64, 192), "radar": (3, 64, 64)}


def window_batch(sensors, b, t, device):
    batch = {s: torch.randn(b, t + 1, *SIZES[s], device=device) for s in sensors if s != "imu"}
    if "imu" in sensors:
        batch["imu"] = torch.randn(b, t, 16, 6, device=device)
    batch["valid"] = {s: torch.ones(b, t, dtype=torch.bool, device=device) for s in sensors}
    return batch


def timed(fn, reps, device):
    """Median seconds per call (robust to other processes on a shared machine), after two warm-ups."""
    for _ in range(2):  # first calls pay for allocator and kernel set-up
        fn()
    times = []
    for _ in range(reps):
        if device == "cuda":
            torch.cuda.synchronize()
        start = time.perf_counter()
        fn()
        if device == "cuda":
            torch.cuda.synchronize()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def train_step_time(name, sensors, reps, device, b=4, t=10):
    model, loss_fn, _ = build_model(name, [f"model.sensors={sensors}"])
    model.to(device).train()
    loss_fn.to(device)
    opt = torch.optim.AdamW(list(model.parameters()) + list(loss_fn.parameters()), lr=1e-3)
    batch = window_batch(model.sensors, b, t, device)
    target = torch_se3.translation_euler_to_pose(torch.randn(b, t, 3, device=device),
                                                 0.05 * torch.randn(b, t, 3, device=device))

    def step():
        opt.zero_grad()
        loss_fn(model(batch), target)["total"].backward()
        opt.step()

    return timed(step, reps, device), parameter_table(model)[-1][1]


def inference_fps(set_name, reps, device, t=10):
    model, _, _ = build_model("paper", [f"model.sensors={set_name}"])
    model.to(device).eval()
    sensors = SENSOR_SETS[set_name]
    batch = window_batch(sensors, 1, t, device)
    stream = StreamingADMFusion(model, window=t)
    for k in range(t + 1):  # fill the cache
        stream.push({**{s: batch[s][:, k] for s in sensors if s != "imu"}, "imu": batch["imu"][:, max(k - 1, 0)]})
    frame = {**{s: batch[s][:, -1] for s in sensors if s != "imu"}, "imu": batch["imu"][:, -1]}
    with torch.no_grad():
        window_s = timed(lambda: model(batch), reps, device)
        stream_s = timed(lambda: stream.push(frame), reps, device)
    return 1.0 / window_s, 1.0 / stream_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=3)
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args()
    logging.basicConfig(level=logging.ERROR)
    dev = args.device
    print(f"device {dev}, torch {torch.__version__}, threads {torch.get_num_threads()}")
    print("input resolution: " + ", ".join(f"{s} {'x'.join(map(str, v))}" for s, v in SIZES.items()) + ", imu 16x6")
    model, _, _ = build_model("paper")
    print("\nparameters, paper config (RLVIO, ResNet-34):\n" + format_parameter_table(parameter_table(model)))
    del model

    print("\ntraining step (forward + backward + AdamW), batch 4, T = 10:")
    base = None
    for name, sensors in (("tiny", "LIO"), ("tiny", "RLVIO"), ("paper", "LIO"), ("paper", "RLVIO")):
        sec, n = train_step_time(name, sensors, args.reps, dev)
        base = base or sec
        print(f"  {name:<6} {sensors:<6} {n / 1e6:6.2f} M params  {sec:7.3f} s/batch  ({sec / base:5.1f}x tiny LIO)")

    print("\ninference, paper config, batch 1, T = 10 (frames/s for each new frame):")
    print(f"  {'sensors':<7} {'window':>8} {'streaming':>10} {'speed-up':>9} {'vs 60 FPS':>10}")
    for set_name in SENSOR_SETS:
        w, s = inference_fps(set_name, args.reps, dev)
        print(f"  {set_name:<7} {w:8.2f} {s:10.2f} {s / w:8.1f}x {s / 60:9.2f}x")


if __name__ == "__main__":
    main()
