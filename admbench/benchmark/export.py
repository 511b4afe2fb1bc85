"""`admbench benchmark export`: every condition's frames as a raw KITTI odometry dataset any KITTI tool reads.

The benchmark's built-in methods read the store through a condition; a method outside admbench (ORB-SLAM3,
LIO-SAM, a user's network) reads files. This writes, for the clean data and each condition × severity ×
condition seed, the store's frames **as the built-in methods see them** (the same `conditions.apply` and
`masked_frames`) in the KITTI odometry layout:

    OUT/<folder>/dataset/sequences/<seq>/velodyne/NNNNNN.bin   float32 x, y, z, 0 (the degraded vertex image's
                                                               filled pixels, the LiDAR frame; a frame without
                                                               a scan is an empty file)
    OUT/<folder>/dataset/sequences/<seq>/image_2/NNNNNN.png    the stored (resized) camera image, degraded,
                                                               rounded to uint8; a missing frame has no file
    OUT/<folder>/dataset/sequences/<seq>/times.txt, calib.txt  P0-P3 scaled to the stored image, Tr (velo ->
                                                               cam0), Tr_imu_to_velo
    OUT/<folder>/dataset/sequences/<seq>/imu.txt              the 16 IMU samples of each frame interval:
                                                               frame, time (s), gyro (rad/s), accel (m/s^2),
                                                               IMU frame; invalid intervals left out
    OUT/<folder>/dataset/poses/<seq>.txt                      ground truth (KITTI, cam0)
    OUT/<folder>/dataset/mapping.txt, OUT/<folder>/raw/...    the KITTI raw side: frame timestamps, the IMU
                                                               as OXTS packets, the raw calib files
                                                               (`export_raw`)

``<folder>`` is `folder_of` (``clean`` or ``CONDITION/SEVERITY/csN``), the layout `--predictions` reads back.
`OUT/export.json` (written last: present = complete) lists every folder, its condition, level and seed, the
frames each sensor lacks, and the store's content hashes. The scan has no intensity (the store keeps none).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from admbench import json_io
from admbench.atomic import write_text_atomic
from admbench.degrade import conditions
from admbench.errors import AdmbenchError, InputError

KIND = "benchmark-export"
INDEX = "export.json"
FORMAT = 1


def folder_of(condition: str, severity: str, condition_seed: int) -> str:
    """The folder (relative) of one exported condition, and of a method's trajectories for it."""
    return conditions.CLEAN if condition == conditions.CLEAN else f"{condition}/{severity}/cs{int(condition_seed)}"


@dataclass
class ExportOptions:
    store: Path
    out: Path
    sequences: list[str] | None = None
    condition_names: list[str] | None = None     #: default: every registered condition (clean always)
    severities: list[str] = field(default_factory=lambda: ["moderate"])
    condition_seeds: list[int] = field(default_factory=lambda: [0])
    overwrite: bool = False


def _matrix_line(name: str, m: np.ndarray) -> str:
    return f"{name}: " + " ".join(f"{v:.12e}" for v in np.asarray(m, dtype=np.float64)[:3, :4].ravel()) + "\n"


def projections(attrs: dict[str, Any], image_hw: tuple[int, int] | None) -> dict[int, np.ndarray]:
    """P0-P3 scaled from the raw image (the size P2 implies) to the stored one."""
    from admbench.preprocess.readers.kitti import expected_image_size

    p2 = np.asarray(attrs["P2"], dtype=np.float64) if "P2" in attrs else None
    raw_wh = expected_image_size(p2) if p2 is not None else None
    scale = np.eye(3)
    if image_hw is not None and raw_wh is not None:
        scale = np.diag([image_hw[1] / raw_wh[0], image_hw[0] / raw_wh[1], 1.0])
    return {k: scale @ np.asarray(attrs[f"P{k}"], dtype=np.float64) for k in range(4) if f"P{k}" in attrs}


def calib_text(attrs: dict[str, Any], image_hw: tuple[int, int] | None) -> str:
    """calib.txt of one sequence: P0-P3 scaled to the stored image, Tr, Tr_imu_to_velo."""
    from admbench.baseline.kiss import lidar_extrinsic

    lines = [_matrix_line(f"P{k}", p) for k, p in projections(attrs, image_hw).items()]
    lines.append(_matrix_line("Tr", lidar_extrinsic(attrs)[0]))
    if "T_velo_imu" in attrs:
        lines.append(_matrix_line("Tr_imu_to_velo", np.asarray(attrs["T_velo_imu"], dtype=np.float64)))
    return "".join(lines)


def _write_scan(path: Path, frame: np.ndarray | None) -> int:
    from admbench.degrade.lidar import image_points

    pts = np.zeros((0, 3)) if frame is None else image_points(frame)
    xyzi = np.zeros((len(pts), 4), dtype=np.float32)
    xyzi[:, :3] = pts
    xyzi.tofile(path)
    return len(pts)


def _write_image(path: Path, chw: np.ndarray) -> None:
    import cv2

    rgb = np.clip(np.rint(np.asarray(chw, dtype=np.float32)), 0, 255).astype(np.uint8).transpose(1, 2, 0)
    if not cv2.imwrite(str(path), np.ascontiguousarray(rgb[:, :, ::-1])):
        raise AdmbenchError(f"{path}: could not write the image")


def export_sequence(view, attrs_store: dict[str, Any], condition: str, severity: str, seed: int,
                    root: Path, drive: tuple[str, str]) -> dict[str, Any]:
    """One sequence of one condition into ``root`` (the folder's ``dataset``) and its raw ``drive`` (date, name)
    beside it; returns what each sensor lacks and where its raw drive is."""
    from admbench.baseline.kiss import lidar_extrinsic
    from admbench.benchmark.export_raw import raw_calib, write_raw_drive
    from admbench.benchmark.method_base import Job, degraded_stream
    from admbench.degrade.context import context_of
    from admbench.eval.trajectory_io import write_kitti

    name = view.name
    params = (attrs_store.get("params") or {}).get("lidar") or {}
    ctx = context_of(view, seed, params)
    job = Job(Path(view.store_path), [name], condition, severity, seed)
    seq = root / "sequences" / name
    n = len(view)
    times = view.read("time").astype(np.float64)
    out: dict[str, Any] = {"frames": n}
    image_hw = None
    if "lidar" in view:
        (seq / "velodyne").mkdir(parents=True, exist_ok=True)
        gone = conditions.masked_frames(condition, severity, "lidar", ctx)
        ok = view.read("lidar_valid").astype(bool) if "lidar_valid" in view else np.ones(n, bool)
        empty = []
        for k in range(n):
            frame = view.read("lidar", k, k + 1).astype(np.float32)
            frame = conditions.apply(condition, severity, "lidar", frame, np.array([k]), ctx)[0]
            missing = (gone is not None and gone[k]) or not ok[k]
            if _write_scan(seq / "velodyne" / f"{k:06d}.bin", None if missing else frame) == 0:
                empty.append(k)
        out["lidar_empty_frames"] = empty
    if "rgb" in view:
        (seq / "image_2").mkdir(parents=True, exist_ok=True)
        rgb, ok = degraded_stream(view, job, ctx, "rgb", "rgb", "rgb_valid")
        image_hw = tuple(rgb.shape[-2:])
        for k in np.flatnonzero(ok):
            _write_image(seq / "image_2" / f"{k:06d}.png", rgb[k])
        out["rgb_missing_frames"] = [int(k) for k in np.flatnonzero(~ok)]
    stream = None
    if "imu" in view:
        imu, ok = degraded_stream(view, job, ctx, "imu", "imu", "imu_valid")
        stream = (imu, ok)
        lines = ["# frame time_s wx wy wz ax ay az (IMU frame; the samples spanning [t(frame-1), t(frame)])\n"]
        for k in np.flatnonzero(ok):
            if k == 0:
                continue
            for t, s in zip(np.linspace(times[k - 1], times[k], imu.shape[1]), imu[k]):
                lines.append(f"{k} {t:.9f} " + " ".join(f"{v:.9e}" for v in s) + "\n")
        write_text_atomic(seq / "imu.txt", "".join(lines))
        out["imu_missing_intervals"] = [int(k) for k in np.flatnonzero(~ok) if k > 0]
    write_text_atomic(seq / "times.txt", "".join(f"{t:.6e}\n" for t in times))
    attrs = dict(view.attrs)
    write_text_atomic(seq / "calib.txt", calib_text(attrs, image_hw))
    t_velo_imu = np.asarray(attrs["T_velo_imu"], dtype=np.float64) if "T_velo_imu" in attrs else None
    calib = raw_calib(projections(attrs, image_hw), lidar_extrinsic(attrs)[0], t_velo_imu, image_hw)
    out["raw"] = write_raw_drive(root.parent, *drive, attrs, times, stream, calib)
    (root / "poses").mkdir(parents=True, exist_ok=True)
    write_kitti(root / "poses" / f"{name}.txt", view.read("pose"))
    return out


def export_conditions(opts: ExportOptions, say: Callable[[str], None] = print) -> dict[str, Any]:
    """Write every (condition, severity, condition seed) of ``opts`` as a KITTI odometry dataset; returns the
    index written last to OUT/export.json."""
    from admbench.benchmark.cells import store_identity
    from admbench.benchmark.export_raw import drive_of, write_mapping
    from admbench.output_paths import refuse_overlap
    from admbench.ownership import check_replaceable, remove_owned, write_marker
    from admbench.store import open_store

    t0 = time.perf_counter()
    if not Path(opts.store).exists():
        raise InputError("no such store", path=opts.store)
    store = open_store(opts.store)
    names = store.sequences()
    sequences = list(opts.sequences or names)
    missing = [q for q in sequences if q not in names]
    if missing:
        raise AdmbenchError(f"--sequences: {', '.join(missing)} not in {opts.store} (it has {', '.join(names)})")
    wanted = conditions.parse_conditions(",".join(opts.condition_names or []), {})
    severities = conditions.parse_severities(",".join(opts.severities))
    out = Path(opts.out)
    refuse_overlap(out, [opts.store])
    if check_replaceable(out, KIND, [opts.store]):
        if (out / INDEX).exists() and not opts.overwrite:
            raise AdmbenchError(f"{out}: already holds a finished export; pass --overwrite to replace it")
        if not (out / INDEX).exists():
            say(f"{out}: an unfinished export (no {INDEX}); writing it anew")
        remove_owned(out, KIND, [opts.store])
    out.mkdir(parents=True, exist_ok=True)
    write_marker(out, KIND)
    drives = {q: drive_of(dict(store[q].attrs), i) for i, q in enumerate(sequences)}
    folders = []
    for cond in wanted:
        for sev in conditions.severities_of(cond, severities):
            for seed in conditions.seeds_of(cond, sev, opts.condition_seeds):
                folders.append((cond, sev, int(seed)))
    index: dict[str, Any] = {"admbench_export": FORMAT, "store": str(opts.store), "dataset": store.attrs.get("dataset"),
                             "store_identity": store_identity(opts.store, sequences), "sequences": sequences,
                             "layout": "KITTI odometry: <folder>/dataset/sequences/<seq>/{velodyne,image_2,times.txt,"
                                       "calib.txt,imu.txt}, <folder>/dataset/poses/<seq>.txt, "
                                       "<folder>/dataset/mapping.txt; KITTI raw: <folder>/raw/<date>/{calib_*.txt,"
                                       "<drive>_sync/velodyne_points/timestamps.txt,<drive>_extract/oxts}",
                             "folders": {}}
    for i, (cond, sev, seed) in enumerate(folders, 1):
        rel = folder_of(cond, sev, seed)
        root = out / rel / "dataset"
        say(f"[{i}/{len(folders)}] {rel}: {', '.join(sequences)}")
        lacks = {q: export_sequence(store[q], dict(store.attrs), cond, sev, seed, root, drives[q]) for q in sequences}
        write_mapping(root, {q: lacks[q]["raw"] for q in sequences})
        c = conditions.get(cond)
        index["folders"][rel] = {"condition": cond, "severity": sev,
                                 "level": c.level(sev) if sev != "-" else None, "unit": c.unit,
                                 "condition_seed": seed, "sensors": list(c.sensors), "sequences": lacks}
    index["seconds"] = round(time.perf_counter() - t0, 3)
    write_text_atomic(out / INDEX, json_io.dumps(index, indent=1))
    say(f"{len(folders)} folder(s) into {out} ({index['seconds']:.0f} s); index {out / INDEX}")
    return index


def read_index(out: Path) -> dict[str, Any]:
    """OUT/export.json of a finished export."""
    try:
        return json.loads((Path(out) / INDEX).read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"not a finished export ({INDEX} unreadable: {exc})", path=out) from None
