"""`admbench check kitti`: what a KITTI odometry tree (and its raw drives) holds for `admbench preprocess kitti`.

What the reader (`admbench.preprocess.readers.kitti`) needs, per sequence: ``sequences/NN/`` with
``velodyne/%06d.bin`` (lidar), ``image_2/%06d.png`` (rgb), ``calib.txt`` (P0-P3 and Tr) and ``times.txt``,
``poses/NN.txt``; for the IMU, the raw drive the odometry->raw table maps it to (``mapping.txt`` beside the tree,
else the devkit's table): ``DATE/DRIVE_sync/velodyne_points/timestamps.txt`` (frame times), the 100 Hz
``DATE/DRIVE_extract/oxts/`` (or the 10 Hz ``DRIVE_sync/oxts/`` with ``--imu-source sync``) and the date's
``calib_{imu_to_velo,velo_to_cam,cam_to_cam}.txt``. Files are counted by name, three scan sizes and one image
header are read, and only the text files are parsed (the reader's own parsers), so a full tree takes seconds.
"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np

from admbench.check.files import child_folders, file_names, spread
from admbench.check.report import Option, Problem, Report, Unit
from admbench.errors import InputError
from admbench.preprocess.readers.image_header import image_size
from admbench.preprocess.readers.kitti import (
    DEVKIT_MAPPING,
    NO_RAW,
    PAPER_TEST,
    PAPER_TRAIN,
    find_mapping,
    paper_split,
    read_calib,
    read_mapping,
)
from admbench.preprocess.readers.kitti_text import check_oxts_packet, check_poses, check_times
from admbench.preprocess.transforms.imu import parse_timestamps

#: The odometry archive each part of a sequence comes in (KITTI's download page).
ARCHIVE = {"velodyne": "data_odometry_velodyne.zip", "image_2": "data_odometry_color.zip",
           "calib": "data_odometry_calib.zip", "times": "data_odometry_calib.zip",
           "poses": "data_odometry_poses.zip"}
#: Sequences with ground truth (poses/NN.txt); 11-21 are KITTI's hidden test set.
WITH_POSES = tuple(f"{i:02d}" for i in range(11))
RAW_CALIB = ("calib_imu_to_velo.txt", "calib_velo_to_cam.txt", "calib_cam_to_cam.txt")
DATE = re.compile(r"\d{4}_\d{2}_\d{2}")
SENSORS = ("lidar", "rgb", "imu")


def _count_frames(unit: Unit, folder: Path, suffix: str, n: int | None, stream: str, part: str) -> int | None:
    """Count ``folder``'s frame files; name the frames without a file and the files past the last frame."""
    names = file_names(folder, (suffix,))
    if names is None:
        unit.add(folder, "folder not found", [stream], [ARCHIVE[part]])
        return None
    if n is not None:
        expected = {f"{k:06d}{suffix}" for k in range(n)}
        missing = sorted(expected - set(names))
        if missing:
            unit.add(folder, f"{len(names)} files for {n} frames: {len(missing)} frame(s) without a file "
                     f"(first {missing[0]})", [stream], [ARCHIVE[part]], kind="mismatch")
        extra = len(set(names) - expected)
        if extra:
            unit.notes.append(f"{folder}: {extra} file(s) beyond the {n} frames of poses/times (not read)")
    elif not names:
        unit.add(folder, f"no {suffix} files", [stream], [ARCHIVE[part]])
    return len(names)


def _check_scans(unit: Unit, folder: Path) -> None:
    """Sizes of three scans (first, middle, last): float32 x, y, z, reflectance, so a multiple of 16 bytes."""
    for name in spread(file_names(folder, (".bin",)) or []):
        size = (folder / name).stat().st_size
        if size == 0 or size % 16:
            unit.add(folder / name, f"size {size} bytes is not a positive multiple of 16 (x, y, z, reflectance "
                     "float32)", ["lidar"], [ARCHIVE["velodyne"]], kind="damaged")


def _check_image(unit: Unit, folder: Path) -> str | None:
    names = file_names(folder, (".png",)) or []
    if not names:
        return None
    size = image_size(folder / names[0])
    if size is None:
        unit.add(folder / names[0], "not a readable PNG header", ["rgb"], [ARCHIVE["image_2"]], kind="damaged")
        return None
    return f"{size[0]}x{size[1]}"


def _text(unit: Unit, path: Path, read, blocks: list[str], fetch: list[str], missing: str = "not found"):
    """``read(path)`` with the reader's own parser; a missing or damaged file is a problem naming it."""
    if not path.is_file():
        unit.add(path, missing, blocks, fetch)
        return None
    try:
        return read(path)
    except InputError as exc:
        unit.add(exc.path or path, f"{exc.problem}" + (f" (line {exc.line})" if exc.line else ""), blocks, fetch,
                 kind="damaged")
        return None


def _odometry(unit: Unit, odo: Path, name: str) -> int | None:
    """The odometry part of one sequence; returns its frame count (poses, else times) when known."""
    seq = odo / "sequences" / name
    calib = _text(unit, seq / "calib.txt", read_calib, ["base"], [ARCHIVE["calib"]])
    times = _text(unit, seq / "times.txt", check_times, ["base"], [ARCHIVE["times"]])
    poses_missing = "not found" if name in WITH_POSES else "not found (KITTI has ground truth for 00-10 only)"
    poses = _text(unit, odo / "poses" / f"{name}.txt", check_poses, ["base"],
                  [ARCHIVE["poses"]] if name in WITH_POSES else [], poses_missing)
    if times is not None:
        bad = np.flatnonzero(np.diff(times) <= 0)
        if bad.size:
            unit.add(seq / "times.txt", f"time {times[bad[0] + 1]} is not after {times[bad[0]]} (line "
                     f"{bad[0] + 2}, non-monotonic)", ["base"], kind="damaged")
    if times is not None and poses is not None and len(times) != len(poses):
        unit.add(odo / "poses" / f"{name}.txt", f"{len(poses)} poses but times.txt has {len(times)} lines",
                 ["base"], kind="mismatch")
    n = len(poses) if poses is not None else len(times) if times is not None else None
    velodyne = _count_frames(unit, seq / "velodyne", ".bin", n, "lidar", "velodyne")
    image_2 = _count_frames(unit, seq / "image_2", ".png", n, "rgb", "image_2")
    _check_scans(unit, seq / "velodyne")
    size = _check_image(unit, seq / "image_2")
    counts = {"velodyne": velodyne, "image_2": image_2, "times": None if times is None else len(times),
              "poses": None if poses is None else len(poses)}
    unit.facts.update(frames=counts, calib=calib is not None, image_size=size)
    shown = ", ".join(f"{k} {'-' if v is None else v}" for k, v in counts.items())
    unit.lines.append(f"odometry: {shown}; calib.txt {'P0-P3, Tr' if calib is not None else '-'}"
                      + (f"; image_2 {size}" if size else ""))
    return n


def _oxts(unit: Unit, folder: Path, tag: str, archive: str, only_for: str = "") -> np.ndarray | None:
    """An OXTS folder: timestamps.txt parsed, data/*.txt counted, the first packet checked."""
    seen = len(unit.problems)
    stamps = _text(unit, folder / "timestamps.txt", parse_timestamps, [tag], [archive])
    names = file_names(folder / "data", (".txt",)) if stamps is not None else None
    if stamps is not None and names is None:
        unit.add(folder / "data", "folder not found", [tag], [archive])
    elif stamps is not None and len(names) != len(stamps):
        unit.add(folder, f"{len(names)} OXTS packets in data/ but {len(stamps)} timestamps", [tag], [archive],
                 kind="mismatch")
    if names:
        _text(unit, folder / "data" / names[0], check_oxts_packet, [tag], [archive])
    if only_for:   # a stream only the other --imu-source reads: said so, not counted against the default
        unit.problems[seen:] = [replace(p, only_for=only_for) for p in unit.problems[seen:]]
    return stamps if names is not None else None


def _rate(stamps: np.ndarray | None) -> str:
    if stamps is None or len(stamps) < 2 or stamps[-1] <= stamps[0]:
        return ""
    return f" ({(len(stamps) - 1) / ((stamps[-1] - stamps[0]) / 1e9):.0f} Hz)"


def _raw(unit: Unit, odo: Path, name: str, n: int | None, raw: Path | None,
         mapping: dict[str, tuple[str, int, int]], source: str, imu_source: str) -> None:
    """The raw drive of one sequence (``source``: where the mapping came from): frame times, both OXTS streams
    (the one ``imu_source`` does not read marked as such), the date's calibration."""
    seq = odo / "sequences" / name
    if name in NO_RAW:
        unit.add(seq, f"no raw drive exists: {NO_RAW[name]} (the IMU needs one)", ["drive"], kind="unavailable")
        unit.lines.append("raw: none exists")
        return
    if name not in mapping:
        unit.add(seq, f"no entry in the odometry->raw mapping ({source}): no IMU", ["drive"], kind="unavailable")
        unit.lines.append("raw: not mapped")
        return
    drive, start, end = mapping[name]
    date = drive.split("_drive_")[0]
    zips = {"extract": f"{drive}_extract.zip", "sync": f"{drive}_sync.zip", "calib": f"{date}_calib.zip"}
    unit.facts["raw"] = {"drive": drive, "start": start, "end": end}
    if raw is None:
        unit.add("--raw", f"no KITTI raw root given or found: the IMU comes from raw drive {drive}", ["drive"],
                 [zips["extract"], zips["sync"], zips["calib"]])
        unit.lines.append(f"raw {drive} (frames {start}-{end}): not checked (no --raw)")
        return
    if n is not None and end - start + 1 != n:
        unit.add(seq, f"the mapping ({source}) gives raw frames {start}-{end} ({end - start + 1}) but the "
                 f"sequence has {n} frames; give --mapping with its frames", ["raw"], kind="mismatch")
    only_sync = "--imu-source sync" if imu_source == "extract" else ""   # what the source not chosen alone reads
    only_extract = "--imu-source extract" if imu_source == "sync" else ""
    sync, extract = raw / date / f"{drive}_sync", raw / date / f"{drive}_extract"
    if not (raw / date).is_dir():
        unit.add(raw / date, f"folder not found (the drive zips and {zips['calib']} unpack here)",
                 ["drive", "imu_extract", "imu_sync"], [zips["extract"], zips["sync"], zips["calib"]])
        unit.lines.append(f"raw {drive} (frames {start}-{end}): no {date}/ folder")
        return
    frames = syn = ext = None
    if not sync.is_dir():
        unit.add(sync, "folder not found (of the _sync drive only velodyne_points/timestamps.txt, the frame times, "
                 "and oxts/ are read)", ["drive", "imu_sync"], [zips["sync"]])
    else:
        velo_ts = sync / "velodyne_points" / "timestamps.txt"
        frames = _text(unit, velo_ts, parse_timestamps, ["drive"], [zips["sync"]], "not found (the raw frame times)")
        if frames is not None and len(frames) <= end:
            unit.add(velo_ts, f"{len(frames)} timestamps, the mapping needs frame {end}", ["raw"], kind="mismatch")
        syn = _oxts(unit, sync / "oxts", "imu_sync", zips["sync"], only_sync)
    if not extract.is_dir():
        unit.add(extract, "folder not found (the 100 Hz OXTS; only oxts/ is read)", ["imu_extract"],
                 [zips["extract"]], only_for=only_extract)
    else:
        ext = _oxts(unit, extract / "oxts", "imu_extract", zips["extract"], only_extract)
    missing = [f for f in RAW_CALIB if not (raw / date / f).is_file()]
    if missing:
        unit.add(raw / date, f"no {', '.join(missing)}", ["imu_extract", "imu_sync"], [zips["calib"]])
    if ext is not None and frames is not None and len(frames) > end and (ext[0] > frames[start] or
                                                                         ext[-1] < frames[end]):
        unit.notes.append(f"{extract / 'oxts'}: the 100 Hz OXTS does not span every frame; windows outside it are "
                          "stored invalid")
    unit.facts["raw"].update(sync_frames=None if frames is None else len(frames),
                             extract_oxts=None if ext is None else len(ext),
                             sync_oxts=None if syn is None else len(syn), calib_missing=missing)
    shown = {"_sync velodyne timestamps": frames, "_extract OXTS": ext, "_sync OXTS": syn}
    unit.lines.append(f"raw {drive} (frames {start}-{end}): " + ", ".join(
        f"{k} {'-' if v is None else len(v)}{_rate(v) if 'OXTS' in k else ''}" for k, v in shown.items())
        + f"; calib {len(RAW_CALIB) - len(missing)}/{len(RAW_CALIB)}")


def find_odometry_root(path: Path) -> Path | None:
    """The folder holding sequences/ (or poses/): ``path``, ``path/dataset`` (the zips' top folder) or
    ``path/odometry/dataset`` (`admbench synth kitti`'s output)."""
    for cand in (path, path / "dataset", path / "odometry" / "dataset"):
        if (cand / "sequences").is_dir() or (cand / "poses").is_dir():
            return cand
    return None


def find_raw_root(path: Path, odo: Path) -> Path | None:
    """A raw root (a folder of YYYY_MM_DD date folders) named ``raw`` beside or above the odometry tree."""
    for cand in dict.fromkeys((path / "raw", odo.parent / "raw", odo.parent.parent / "raw")):
        if any(DATE.fullmatch(d) for d in child_folders(cand)):
            return cand
    return None


def _stopped(sensors: tuple[str, ...], source: str, allow: bool, with_raw: bool):
    """Whether a sequence's problems stop `preprocess kitti` with these options (as the reader decides)."""
    def stopped(problems: list[Problem]) -> bool:
        tags = set().union(*(p.blocks for p in problems)) if problems else set()
        if tags & ({"base"} | set(sensors) - {"imu"} | ({"raw"} if with_raw else set())):
            return True
        if "imu" not in sensors:
            return False
        if "drive" in tags:
            return not allow
        return f"imu_{source}" in tags
    return stopped


_GIVES_UP = {"lidar": "no LiDAR", "rgb": "no camera", "imu": "no IMU"}


def _options(odo: str, raw: Path | None, source: str, mapping: Path | None) -> list[Option]:
    """The default command, then variants: another IMU source, missing IMU allowed, fewer streams."""
    head, out_arg = ["admbench", "preprocess", "kitti", odo], ["-o", "kitti.zarr"]
    with_raw = [*head, "--raw", str(raw), *out_arg] if raw is not None else None
    without = [*head, *out_arg]
    tail = ["--mapping", str(mapping)] if mapping is not None else []
    out = [Option(tuple([*(with_raw or without), *tail, *(["--imu-source", source] if source != "extract" else [])]),
                  "", _stopped(SENSORS, source, False, raw is not None))]
    for sensors in (SENSORS, ("lidar", "imu"), ("rgb", "imu"), ("lidar", "rgb"), ("lidar",), ("rgb",)):
        streams = [] if sensors == SENSORS else ["--sensors", ",".join(sensors)]
        lost = [_GIVES_UP[s] for s in SENSORS if s not in sensors]
        if "imu" not in sensors:
            out.append(Option(tuple([*without, *streams]), ", ".join(lost), _stopped(sensors, source, False, False),
                              "no IMU"))
            continue
        if with_raw is None:
            continue
        for src in dict.fromkeys((source, "extract", "sync")):
            src_args = ["--imu-source", src] if src != "extract" else []
            imu = "10 Hz IMU from the _sync drives" if src == "sync" else ""
            for allow in (False, True):
                why = ", ".join([*lost, *([imu] if imu else []),
                                 *(["no IMU where a sequence has no raw drive"] if allow else [])])
                out.append(Option(tuple([*with_raw, *tail, *streams, *src_args,
                                         *(["--allow-missing-imu"] if allow else [])]),
                                  why, _stopped(sensors, src, allow, True), "IMU"))
    return out


def check_kitti(path: str | Path, *, raw: str | Path | None = None, mapping: str | Path | None = None,
                imu_source: str = "extract") -> Report:
    """Check a KITTI odometry tree (``path``: the ``dataset`` folder, its parent, or a synth output) and its raw
    drives (``raw``, else a ``raw/`` folder found beside it) for `admbench preprocess kitti`."""
    path = Path(path)
    if not path.is_dir():
        raise InputError("no such folder", path=path)
    if raw is not None and not Path(raw).is_dir():
        raise InputError("no such folder (--raw)", path=raw)
    if mapping is not None and not Path(mapping).is_file():
        raise InputError("no such file (--mapping)", path=mapping)
    odo = find_odometry_root(path)
    raw_path = Path(raw) if raw is not None else find_raw_root(path, odo) if odo is not None else None
    report = Report("kitti", options=_options(str(odo or path / "dataset"), raw_path, imu_source,
                                              Path(mapping) if mapping else None))
    if odo is None:
        report.header.append(f"KITTI odometry: {path}: no sequences/ or poses/ here, nor in dataset/ or "
                             "odometry/dataset/")
        report.problems.append(Problem(str(path / "dataset" / "sequences"), "not found (the odometry zips unpack "
                                       "to dataset/)", frozenset({"base"}),
                                       tuple(dict.fromkeys(ARCHIVE.values()))))
        return report
    table, source = DEVKIT_MAPPING, "the devkit table"
    map_path = Path(mapping) if mapping is not None else find_mapping(odo)
    if map_path is not None:
        try:
            table, source = read_mapping(map_path), str(map_path)
        except InputError as exc:
            if mapping is not None:   # the file named on the command line: bad usage (exit 2)
                raise
            report.header.append(f"KITTI odometry: {odo}")
            report.problems.append(Problem(str(exc.path or map_path), exc.problem + (f" (line {exc.line})" if
                                           exc.line else "") + "; preprocess reads it too", frozenset({"base"}),
                                           kind="damaged"))
            return report
    report.header.append(f"KITTI odometry: {odo} (odometry->raw mapping: {source})")
    report.header.append(f"KITTI raw: {raw_path}" + ("" if raw is not None or raw_path is None else
                                                       f" (found beside the tree; preprocess needs --raw {raw_path})")
                         if raw_path is not None else "KITTI raw: none (no --raw given, no raw/ beside the tree)")
    report.header.append(f"IMU source: {imu_source} ({'100 Hz _extract' if imu_source == 'extract' else '10 Hz _sync'}"
                         " OXTS)")
    folders = [d for d in child_folders(odo / "sequences") if re.fullmatch(r"\d{2}", d)]
    posed = sorted(p[:-4] for p in (file_names(odo / "poses", (".txt",)) or []) if re.fullmatch(r"\d{2}\.txt", p))
    names = sorted(set(posed) | {d for d in folders if d in WITH_POSES})
    if not names:
        report.problems.append(Problem(str(odo / "poses"), "no poses/NN.txt and no sequences/NN folder of 00-10",
                                       frozenset({"base"}), (ARCHIVE["poses"], ARCHIVE["velodyne"])))
    hidden = [d for d in folders if d not in names]
    if hidden:
        report.notes.append(f"sequences {', '.join(hidden)}: no ground truth (KITTI's test set); preprocess "
                            "leaves them out")
    absent = [s for s in (*PAPER_TRAIN, *PAPER_TEST) if s not in names]
    if absent and names:
        report.notes.append(f"not here: {', '.join(sorted(absent))} (the paper trains on "
                            f"{', '.join(PAPER_TRAIN)} and tests on {', '.join(PAPER_TEST)})")
    for name in names:
        split = paper_split(name)
        unit = Unit(name, lines=[f"sequence {name}" + (f" (paper: {split})" if split else "")])
        n = _odometry(unit, odo, name)
        _raw(unit, odo, name, n, raw_path, table, source, imu_source)
        report.units.append(unit)
    return report
