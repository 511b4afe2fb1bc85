"""Throughput of `admbench synth kitti`: a 300-frame KITTI-layout sequence, frames/s per configuration.

All configurations run from this one process. The baseline is the real-sensor defaults (HDL-64E
64 x 2083, 1241x376 camera with shadows) rendered without frame workers; each other configuration
prints its time and its speed ratio against it.
Then one CARLA-Loc-layout town (3 weathers x static/dynamic) at the demo's sensor sizes, one process
against one per core. First, the ray casts of one frame (LiDAR sweep + camera rays) against the frame's
scene rebuilt whole (static world and cars in one hierarchy, as a frame was cast before) and against the
static world's kept hierarchy plus a per-frame car scene (what the generators do), with the share of
rays whose closest hit differs between the two.
Usage: .venv/bin/python benchmarks/bench_synth.py [--frames 300] [--only NAME] [--casts-only]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

from admbench.synth import generate_carla_loc, generate_kitti
from admbench.synth.carla_loc import CarlaSensors
from admbench.synth.world import WorldOptions

CONFIGS = {
    "defaults, 1 process (64x2083 LiDAR, 1241x376 cam)": {"workers": 1},
    "defaults, one process per core": {},
    "no shadows, 1 process": {"shadows": False, "workers": 1},
    "half-size camera 620x188, 1 process": {"image_size": (620, 188), "workers": 1},
    "CPU demo (32x512 LiDAR, 310x94 camera), 1 process": {"lidar_beams": 32, "lidar_columns": 512,
                                                          "image_size": (310, 94), "workers": 1},
    "CPU demo, one process per core": {"lidar_beams": 32, "lidar_columns": 512, "image_size": (310, 94)},
    "CPU demo in the plain street (WorldOptions.plain()), 1 process": {
        "lidar_beams": 32, "lidar_columns": 512, "image_size": (310, 94), "workers": 1, "plain": True},
}


def bench_casts(frames: int = 40) -> None:
    """Per-frame ray casting: whole-scene rebuild (baseline) vs kept static hierarchy + car scene."""
    import numpy as np
    import open3d as o3d

    from admbench.synth.camera import pixel_rays, rotate
    from admbench.synth.kitti import KittiSynthOptions, scene
    from admbench.synth.kitti_calib import build_calib
    from admbench.synth.raycast import _rays, cast

    opts = KittiSynthOptions(frames=frames * 5, seed=0, image_size=(310, 94), lidar_beams=32, lidar_columns=512)
    calib = build_calib(opts.image_size)
    traj, world, n = scene(opts, "00", calib)
    rng = np.random.default_rng(0)
    lidar = rng.normal(size=(32 * 512, 3)).astype(np.float32)
    lidar /= np.linalg.norm(lidar, axis=1, keepdims=True)
    cam = pixel_rays(calib.P[2][:, :3], *opts.image_size).astype(np.float32)
    whole = kept = 0.0
    differ = total = 0
    for k in range(0, n, 5):
        tk = k * opts.frame_period
        pose = traj.pose(np.array([tk]))[0]
        o = pose[:3, 3].astype(np.float32)
        dirs = np.concatenate([lidar, rotate(cam, pose[:3, :3].astype(np.float32))])
        t0 = time.perf_counter()
        frame_scene = world.scene_at(tk)   # the cars of this instant (both ways need them)
        t_cars = time.perf_counter() - t0
        t0 = time.perf_counter()
        hits = cast(frame_scene, o, dirs)
        kept += t_cars + time.perf_counter() - t0
        t0 = time.perf_counter()
        one = o3d.t.geometry.RaycastingScene()
        for mesh in frame_scene.meshes:
            one.add_triangles(o3d.core.Tensor(mesh.vertices), o3d.core.Tensor(mesh.triangles))
        t_one = one.cast_rays(_rays(o, dirs))["t_hit"].numpy()
        whole += t_cars + time.perf_counter() - t0
        differ += int(np.sum(~((t_one == hits.t.astype(np.float32)) | (np.isinf(t_one) & np.isinf(hits.t)))))
        total += len(dirs)
    m = len(range(0, n, 5))
    print(f"ray casts per frame ({len(lidar)} LiDAR + {len(cam)} camera rays, {m} frames): whole scene rebuilt "
          f"{whole / m * 1e3:.1f} ms, kept static + car scene {kept / m * 1e3:.1f} ms, speed x{whole / kept:.2f}; "
          f"closest-hit distances differing: {differ} of {total}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--only", default=None, help="run only configurations whose name contains this text")
    ap.add_argument("--casts-only", action="store_true", help="only the per-frame ray-casting comparison")
    args = ap.parse_args()
    bench_casts()
    if args.casts_only:
        return
    base = None
    times: dict[str, float] = {}
    for name, kw in CONFIGS.items():
        if args.only and args.only not in name and base is not None:
            continue
        tmp = Path(tempfile.mkdtemp(prefix="bench_synth_"))
        try:
            kw = dict(kw)
            if kw.pop("plain", False):
                kw["world"] = WorldOptions.plain()
            t0 = time.perf_counter()
            s = generate_kitti(tmp / "out", frames=args.frames, seed=0, **kw)
            dt = time.perf_counter() - t0
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        base = base or dt
        times[name] = dt
        pts = s["sequences"]["00"]["mean_points_per_scan"]
        print(f"{name:52s} {args.frames} frames {dt:7.1f} s  {args.frames / dt:6.2f} frames/s  "
              f"{pts:9.0f} pts/scan  speed x{base / dt:.2f} vs defaults", flush=True)
        street = times.get("CPU demo (32x512 LiDAR, 310x94 camera), 1 process")
        if kw.get("world") is not None and street:
            print(f"    the street costs x{street / dt:.2f} the plain street's time", flush=True)

    demo_sensors = CarlaSensors(lidar_channels=32, lidar_points_per_second=32 * 512 * 10, camera_width=320,
                                camera_height=240)
    carla_base = None
    for workers in (1, None):
        tmp = Path(tempfile.mkdtemp(prefix="bench_synth_carla_"))
        try:
            t0 = time.perf_counter()
            generate_carla_loc(tmp / "out", towns=("Town01",), frames=args.frames, seed=0, sensors=demo_sensors,
                               workers=workers)
            dt = time.perf_counter() - t0
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        carla_base = carla_base or dt
        name = f"CARLA-Loc town, demo sizes, {'1 process' if workers == 1 else 'one process per core'}"
        print(f"{name:52s} {args.frames} frames {dt:7.1f} s  {args.frames / dt:6.2f} frames/s  "
              f"speed x{carla_base / dt:.2f} vs 1 process", flush=True)


if __name__ == "__main__":
    main()
