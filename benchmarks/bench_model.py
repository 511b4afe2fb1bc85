"""ADM-Fusion speed on this machine: training step time and inference frames/s, window vs streaming.

    .venv/bin/python benchmarks/bench_model.py [--reps N] [--device cpu|cuda] [--resolution demo|paper]

`--resolution demo` (default) uses the reduced CPU-demo input size (lidar 32x256, rgb 64x192, radar 64x64,
IMU 16x6), stated in the output. `--resolution paper` measures inference only, of the paper RLVIO and LVIO
models at the stores' default sizes (LiDAR 64x1024, RGB 192x640, radar BEV 100x64), at fp32 and bf16, with
peak memory (`paper_inference`). "window" re-encodes the whole T-step window for each new frame; "streaming"
(StreamingADMFusion) encodes only the new frame and reruns temporal + fusion on cached features.
The paper reports 60-70 FPS on an RTX 3050 Ti (input resolution not stated there).
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import torch

from admbench.geometry import torch_se3
from admbench.models import SENSOR_SETS, StreamingADMFusion, build_model, format_parameter_table, parameter_table

sys.path.insert(0, str(Path(__file__).resolve().parent))   # its sibling modules, however this file is run
from model_timing import stream_frames, timed, window_batch  # noqa: E402

SIZES = {"lidar": (6, 32, 256), "rgb": (3, 64, 192), "radar": (3, 64, 64)}


def train_step_time(name, sensors, reps, device, b=4, t=10):
    model, loss_fn, _ = build_model(name, [f"model.sensors={sensors}"])
    model.to(device).train()
    loss_fn.to(device)
    opt = torch.optim.AdamW(list(model.parameters()) + list(loss_fn.parameters()), lr=1e-3)
    batch = window_batch(model.sensors, b, t, device, SIZES)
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
    batch = window_batch(sensors, 1, t, device, SIZES)
    stream = StreamingADMFusion(model, window=t)
    fill, frame = stream_frames(batch, sensors, t)
    for f in fill:  # fill the cache
        stream.push(f)
    with torch.no_grad():
        window_s = timed(lambda: model(batch), reps, device)
        stream_s = timed(lambda: stream.push(frame), reps, device)
    return 1.0 / window_s, 1.0 / stream_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=None,
                        help="timed calls per figure (default 3 at demo size; paper size: 2 on a CPU, 30 on CUDA)")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--resolution", choices=("demo", "paper"), default="demo")
    parser.add_argument("--json", type=Path, default=None, help="paper resolution: also write the rows here")
    parser.add_argument("--bf16-window", action="store_true",
                        help="paper resolution on a CPU without native bf16: time the bf16 window too (minutes)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.ERROR)
    dev = args.device
    print(f"device {dev}, torch {torch.__version__}, threads {torch.get_num_threads()}")
    if args.resolution == "paper":
        from paper_inference import run

        run(dev, args.reps, json_path=args.json, bf16_window=args.bf16_window)
        return
    args.reps = args.reps or 3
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
