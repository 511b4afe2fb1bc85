"""The KITTI raw side of an exported folder: frame timestamps, the IMU as OXTS packets, raw calib files.

The odometry layout has no wall-clock times and no IMU; tools that take them from KITTI raw (LIO
pipelines, pykitti.raw, admbench's own reader) read this tree, with the devkit-format ``mapping.txt``
beside the odometry root telling them which drive and frames belong to each sequence:

    <folder>/raw/<DATE>/calib_{cam_to_cam,velo_to_cam,imu_to_velo}.txt
    <folder>/raw/<DATE>/<DRIVE>_sync/velodyne_points/timestamps.txt   one stamp per odometry frame
    <folder>/raw/<DATE>/<DRIVE>_extract/oxts/{timestamps.txt,dataformat.txt,data/NNNNNNNNNN.txt}
    <folder>/dataset/mapping.txt                                     SEQ: DRIVE 0 N-1

The OXTS stream is the degraded IMU a built-in method reads: each valid interval's 16 samples at their
times, the first 15 of them where the next interval is valid too (its first sample is at the same
instant), so the stream has no duplicate stamp and a missing interval is a gap in it. Only the
inertial fields carry data: ax..az and wx..wz are the samples (IMU frame), af..au and wf..wu repeat them
unlevelled (the store keeps no attitude to level them with). The navigation solution is written as
absent (navstat, numsats and the GPS modes 0; position at one fixed point, attitude and velocity zero,
accuracies 1e6): the store's navigation solution is its ground truth, which no method may be handed.
Camera calibration is the rectified one (P_rect scaled to the stored image, R_rect the identity): the
store keeps no unrectified intrinsics.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from admbench.atomic import write_text_atomic

#: The date (and noon as the start) of a store that records no wall-clock origin (a CARLA-Loc store).
NO_ORIGIN = "1970-01-01T12:00:00.000000000"
NO_FIX_ACCURACY = 1e6   #: pos_accuracy / vel_accuracy of a packet without a navigation solution
MAPPING_HEADER = "Nr.     Sequence name     Start   End\n"


def drive_of(attrs: dict[str, Any], index: int) -> tuple[str, str]:
    """(date, drive) of one sequence: the raw drive it was read from if the store names it as KITTI does
    (``DATE_drive_NNNN``: it becomes a path part), else ``DATE_drive_NNNN`` of its time origin's date."""
    from admbench.preprocess.readers.kitti import DRIVE_NAME

    raw = attrs.get("raw") if isinstance(attrs.get("raw"), dict) else {}
    drive, date = str(raw.get("drive", "")), str(raw.get("date", ""))
    if DRIVE_NAME.fullmatch(drive) and drive.startswith(date + "_drive_"):   # a path part only as KITTI names it
        return date, drive
    try:
        date = str(np.datetime64(attrs.get("time_origin") or NO_ORIGIN, "D")).replace("-", "_")
    except (TypeError, ValueError):
        date = NO_ORIGIN[:10].replace("-", "_")
    if not re.fullmatch(r"\d{4}_\d{2}_\d{2}", date):
        date = NO_ORIGIN[:10].replace("-", "_")
    return date, f"{date}_drive_{index + 1:04d}"


def _stamps(origin_ns: int, seconds: np.ndarray) -> str:
    ns = origin_ns + np.rint(np.asarray(seconds, dtype=np.float64) * 1e9).astype(np.int64)
    return "".join(str(np.datetime64(int(v), "ns")).replace("T", " ") + "\n" for v in ns)


def imu_stream(times: np.ndarray, imu: np.ndarray, ok: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(M,) sample times (s) and (M, 6) samples (wx wy wz ax ay az) of the valid intervals, as one stream."""
    t_out, x_out = [], []
    n, per = imu.shape[0], imu.shape[1]
    for k in range(1, n):
        if not ok[k]:
            continue
        take = per - 1 if k + 1 < n and ok[k + 1] else per
        t_out.append(np.linspace(times[k - 1], times[k], per)[:take])
        x_out.append(np.asarray(imu[k], dtype=np.float64)[:take])
    if not t_out:
        return np.zeros(0), np.zeros((0, imu.shape[2]))
    return np.concatenate(t_out), np.concatenate(x_out)


def oxts_rows(samples: np.ndarray) -> np.ndarray:
    """(M, 30) OXTS fields of inertial samples without a navigation solution (see the module docstring)."""
    from admbench.synth.oxts import ALT0, LAT0, LON0

    rows = np.zeros((len(samples), 30))
    rows[:, 0:3] = LAT0, LON0, ALT0
    rows[:, 11:14] = rows[:, 14:17] = samples[:, 3:6]
    rows[:, 17:20] = rows[:, 20:23] = samples[:, 0:3]
    rows[:, 23:25] = NO_FIX_ACCURACY
    return rows


def _matrix(m: np.ndarray) -> str:
    return " ".join(f"{v:.12e}" for v in np.asarray(m, dtype=np.float64).ravel())


def raw_calib(projections: dict[int, np.ndarray], tr: np.ndarray, t_velo_imu: np.ndarray | None,
              image_hw: tuple[int, int] | None) -> dict[str, str]:
    """The three raw calib files (pykitti.raw's names): rectified cameras, velodyne -> cam0, IMU -> velodyne."""
    lines = ["calib_time: unknown (written by admbench benchmark export)"]
    for i, p in sorted(projections.items()):
        if image_hw is not None:
            lines.append(f"S_rect_0{i}: {image_hw[1]:.6e} {image_hw[0]:.6e}")
        lines += [f"R_rect_0{i}: {_matrix(np.eye(3))}", f"P_rect_0{i}: {_matrix(p[:3, :4])}"]
    out = {"calib_cam_to_cam.txt": "\n".join(lines) + "\n",
           "calib_velo_to_cam.txt": f"calib_time: unknown\nR: {_matrix(tr[:3, :3])}\nT: {_matrix(tr[:3, 3])}\n"}
    if t_velo_imu is not None:
        out["calib_imu_to_velo.txt"] = f"calib_time: unknown\nR: {_matrix(t_velo_imu[:3, :3])}\n" \
                                       f"T: {_matrix(t_velo_imu[:3, 3])}\n"
    return out


def write_raw_drive(folder: Path, date: str, drive: str, attrs: dict[str, Any], times: np.ndarray,
                    imu: tuple[np.ndarray, np.ndarray] | None, calib: dict[str, str]) -> dict[str, Any]:
    """One sequence's raw drive under ``folder``/raw; returns what the index records of it."""
    from admbench.synth.oxts import DATAFORMAT, format_packet

    day = folder / "raw" / date
    origin = int(np.datetime64(attrs.get("time_origin") or NO_ORIGIN, "ns").astype(np.int64))
    sync = day / f"{drive}_sync" / "velodyne_points"
    sync.mkdir(parents=True, exist_ok=True)
    write_text_atomic(sync / "timestamps.txt", _stamps(origin, times))
    for name, text in calib.items():   # one set per date folder: the same store, the same calibration
        write_text_atomic(day / name, text)
    info: dict[str, Any] = {"drive": drive, "date": date, "start": 0, "end": len(times) - 1}
    if imu is not None:
        oxts = day / f"{drive}_extract" / "oxts"
        (oxts / "data").mkdir(parents=True, exist_ok=True)
        t, samples = imu_stream(times, *imu)
        for j, row in enumerate(oxts_rows(samples)):
            (oxts / "data" / f"{j:010d}.txt").write_text(format_packet(row))
        write_text_atomic(oxts / "dataformat.txt", DATAFORMAT)
        write_text_atomic(oxts / "timestamps.txt", _stamps(origin, t))   # last: the packets are all there
        info["oxts_packets"] = len(t)
    return info


def write_mapping(dataset: Path, drives: dict[str, dict[str, Any]]) -> None:
    """dataset/mapping.txt in the devkit's format: sequence -> raw drive and frames."""
    lines = [MAPPING_HEADER] + [f"{seq}: {d['drive']} {d['start']:06d} {d['end']:06d}\n"
                                for seq, d in sorted(drives.items())]
    write_text_atomic(dataset / "mapping.txt", "".join(lines))
