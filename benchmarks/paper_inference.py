"""Inference speed and memory of the paper RLVIO and LVIO models at the stores' default input sizes.

Sizes come from where the stores get them: LiDAR `admbench.defaults.LIDAR` (64x1024), RGB `admbench.defaults.RGB`
(192x640), radar BEV `RadarBEVParams().shape` (100x64). Each (sensors, precision) runs in a fresh process, so its
peak memory is its own: on CUDA `torch.cuda.max_memory_allocated`, on a CPU the growth of the peak RSS
(`resource.getrusage`) over the process before the model was built; both include weights, inputs and activations.
bf16 is autocast. On a CPU without native bf16 (no AVX512-BF16 / AMX) it is emulated, some 50x slower than fp32
(one paper-size window: about two minutes on two cores), so there bf16 is timed once, streaming only, with the
stream's cache filled at fp32; `bf16_window=True` times the bf16 window too.
"""

from __future__ import annotations

import json
import multiprocessing
import resource
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import torch

from admbench.defaults import LIDAR, RGB
from admbench.preprocess.transforms.radar import RadarBEVParams

SIZES = {"lidar": (6, LIDAR["height"], LIDAR["width"]), "rgb": (3, RGB["height"], RGB["width"]),
         "radar": (3, *RadarBEVParams().shape)}
SETS = ("RLVIO", "LVIO")
PRECISIONS = ("fp32", "bf16")
PAPER_FPS = "60-70 FPS on an RTX 3050 Ti"


def default_reps(device: str) -> tuple[int, int]:
    """(warm-ups, timed reps): a paper-size window takes seconds on a few CPU cores, milliseconds on a GPU."""
    return (3, 30) if device.startswith("cuda") else (1, 2)


def cpu_has_native_bf16() -> bool:
    """Whether the CPU flags name bf16 arithmetic (Linux /proc/cpuinfo; False where unknown)."""
    try:
        flags = Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    return any(f in flags for f in ("avx512_bf16", "amx_bf16"))


def _peak_rss_mib() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return usage / 2**20 if sys.platform == "darwin" else usage / 2**10  # bytes on macOS, KiB on Linux


def measure_one(set_name: str, precision: str, device: str, warmup: int, reps: int, t: int = 10,
                window: bool = True, fill_precision: str | None = None) -> dict:
    """Window (unless not ``window``) and streaming frames/s and peak memory of one model, in a process of its
    own; the stream's cache is filled at ``fill_precision`` (default: ``precision``)."""
    from model_timing import stream_frames, timed, window_batch

    from admbench.models import SENSOR_SETS, StreamingADMFusion, build_model
    from admbench.train.precision import autocast

    torch.manual_seed(0)
    dev = torch.device(device)
    rss0 = _peak_rss_mib()
    if dev.type == "cuda":
        torch.cuda.reset_peak_memory_stats(dev)
    model, _, _ = build_model("paper", [f"model.sensors={set_name}"])
    model.to(dev).eval()
    batch = window_batch(SENSOR_SETS[set_name], 1, t, dev, SIZES)
    stream = StreamingADMFusion(model, window=t)
    fill, frame = stream_frames(batch, SENSOR_SETS[set_name], t)
    with torch.no_grad():
        with autocast(dev, fill_precision or precision):
            for f in fill:  # T + 1 frames fill the cache: every timed push then sees a full window
                stream.push(f)
        with autocast(dev, precision):
            window_s = timed(lambda: model(batch), reps, device, warmup) if window else None
            stream_s = timed(lambda: stream.push(frame), reps, device, warmup)
    paths = sorted({m.last_path for m in model.modules() if hasattr(m, "last_path")})
    peak = (torch.cuda.max_memory_allocated(dev) / 2**20 if dev.type == "cuda" else _peak_rss_mib() - rss0)
    return {"sensors": set_name, "precision": precision, "device": device,
            "window_fps": 1.0 / window_s if window_s else None, "streaming_fps": 1.0 / stream_s, "peak_mib": peak,
            "peak_kind": "cuda max_memory_allocated" if dev.type == "cuda" else "peak RSS growth",
            "params_M": sum(p.numel() for p in model.parameters()) / 1e6, "mamba_path": ",".join(paths),
            "warmup": warmup, "reps": reps, "threads": torch.get_num_threads(),
            "cache_filled_at": fill_precision or precision}


def run(device: str, reps: int | None = None, sets=SETS, precisions=PRECISIONS, json_path: Path | None = None,
        t: int = 10, bf16_window: bool = False) -> list[dict]:
    """Measure every (sensors, precision) in turn, each in a fresh process, and print the table."""
    warmup, default = default_reps(device)
    reps = reps or default
    emulated = not device.startswith("cuda") and not cpu_has_native_bf16()
    bf16_note = "" if not emulated else \
        ("\nthis CPU has no native bf16: bf16 is emulated (far slower than fp32), timed with 0 warm-up + 1 rep, the"
         " stream's cache filled at fp32" + ("" if bf16_window else "; bf16 window skipped (minutes per window),"
                                              " --bf16-window times it"))
    print("inference at the stores' default sizes: " + ", ".join(f"{s} {'x'.join(map(str, v[1:]))}"
                                                              for s, v in SIZES.items()) + ", imu 16x6")
    print(f"paper config, batch 1, T = {t}, device {device}, {warmup} warm-up + {reps} timed reps (median) "
          f"per figure{bf16_note}")
    ctx = multiprocessing.get_context("spawn")
    rows = []
    print(f"  {'sensors':<7} {'prec':<5} {'window':>8} {'streaming':>10} {'peak MiB':>9}  vs paper's {PAPER_FPS}")
    for set_name in sets:
        for precision in precisions:
            slow = emulated and precision == "bf16"
            args = (set_name, precision, device, 0 if slow else warmup, 1 if slow else reps, t,
                    bf16_window or not slow, "fp32" if slow else None)
            with ProcessPoolExecutor(1, mp_context=ctx) as pool:
                row = pool.submit(measure_one, *args).result()
            rows.append(row)
            window = "skipped" if row["window_fps"] is None else f"{row['window_fps']:.2f}"
            print(f"  {set_name:<7} {precision:<5} {window:>8} {row['streaming_fps']:10.2f} "
                  f"{row['peak_mib']:9.0f}  streaming {row['streaming_fps'] / 60:.3f}x of 60 FPS", flush=True)
    kind = rows[0]["peak_kind"] if rows else ""
    print(f"frames/s for each new frame; peak memory: {kind} (weights + inputs + activations); "
          f"mamba path {rows[0]['mamba_path'] if rows else '-'}, {rows[0]['threads'] if rows else '-'} threads")
    if json_path is not None:
        json_path.write_text(json.dumps(rows, indent=2))
        print(f"results: {json_path}")
    return rows
