"""Reader for KITTI odometry + KITTI raw (IMU, frame times): `open_kitti`.

Odometry scans and calib.txt come through pykitti's readers, times.txt and poses through the
line-checked parsers of `kitti_text` (pykitti.odometry's parsing, with file and line on errors); the
100 Hz OXTS of the mapped raw `_extract` drive and calib_imu_to_velo.txt through `pykitti.raw`.
The devkit's odometry->raw table (or a `mapping.txt` in the same format) gives the raw sync
frame Start+i of odometry frame i; its velodyne timestamp (ns precision) is the frame time.
Poses are kept exactly as in poses/NN.txt (body = rectified cam0, DESIGN §2).
"""

from __future__ import annotations

import hashlib
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import timedelta
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from admbench.config.preprocess import KITTI_IMU_SOURCES, ImuParams, KittiReader
from admbench.errors import InputError
from admbench.geometry.se3 import is_rotation
from admbench.preprocess.readers.base import DatasetSpec, RawFrame
from admbench.preprocess.readers.kitti_text import check_oxts_folder, check_poses, check_times
from admbench.preprocess.transforms.imu import imu_windows, parse_timestamps

#: The devkit readme's "Mapping to Raw Data" table: sequence -> (raw drive, first, last sync frame).
DEVKIT_MAPPING: dict[str, tuple[str, int, int]] = {
    "00": ("2011_10_03_drive_0027", 0, 4540), "01": ("2011_10_03_drive_0042", 0, 1100),
    "02": ("2011_10_03_drive_0034", 0, 4660), "03": ("2011_09_26_drive_0067", 0, 800),
    "04": ("2011_09_30_drive_0016", 0, 270), "05": ("2011_09_30_drive_0018", 0, 2760),
    "06": ("2011_09_30_drive_0020", 0, 1100), "07": ("2011_09_30_drive_0027", 0, 1100),
    "08": ("2011_09_30_drive_0028", 1100, 5170), "09": ("2011_09_30_drive_0033", 0, 1590),
    "10": ("2011_09_30_drive_0034", 0, 1200),
}
#: Sequences whose raw drive KITTI does not distribute.
NO_RAW = {"03": "2011_09_26_drive_0067 was removed from KITTI raw"}
CALIB_KEYS = ("P0", "P1", "P2", "P3", "Tr")
IMU_SOURCES = KITTI_IMU_SOURCES
#: The `imu` parameters a caller leaves out.
IMU_DEFAULTS = ImuParams()
DRIVE_NAME = re.compile(r"\d{4}_\d{2}_\d{2}_drive_\d{4}")
SEQUENCE_NAME = re.compile(r"\d{2}")

#: The ADM-Fusion paper's KITTI split (§IV-A): train on these, test on 05, 07 and 10.
PAPER_TRAIN = ("00", "01", "02", "04", "06", "08", "09")
PAPER_TEST = ("05", "07", "10")


def paper_split(sequence: str) -> str | None:
    """'train' / 'test' per the paper's split; None for sequences it does not use (03, 11-21)."""
    return "train" if sequence in PAPER_TRAIN else "test" if sequence in PAPER_TEST else None


def read_mapping(path: str | Path) -> dict[str, tuple[str, int, int]]:
    """Parse a devkit-format mapping table (`NN: DATE_drive_XXXX SSSSSS EEEEEE`, one header line)."""
    path = Path(path)
    table: dict[str, tuple[str, int, int]] = {}
    try:
        text = path.read_bytes().decode("ascii")
    except UnicodeDecodeError as exc:
        raise InputError(f"not ASCII text (byte {exc.start})", path=path) from None
    for i, line in enumerate(text.splitlines()):
        parts = line.split()
        if not parts or parts[0].startswith("Nr"):
            continue
        try:
            seq, drive, start, end = parts[0].rstrip(":"), parts[1], int(parts[2]), int(parts[3])
        except (IndexError, ValueError):
            raise InputError(f"expected 'NN: DATE_drive_XXXX START END', got {line.strip()!r}", path=path,
                             line=i + 1) from None
        if not DRIVE_NAME.fullmatch(drive) or not SEQUENCE_NAME.fullmatch(seq) or end < start or \
                not (parts[2].isdigit() and parts[3].isdigit()) or len(parts) != 4:
            raise InputError(f"bad mapping entry {line.strip()!r}", path=path, line=i + 1)
        table[seq] = (drive, start, end)
    return table


def find_mapping(odometry_root: Path) -> Path | None:
    """A mapping.txt beside or inside the odometry root, if any."""
    for cand in (odometry_root.parent / "mapping.txt", odometry_root / "mapping.txt"):
        if cand.is_file():
            return cand
    return None


def read_calib(path: Path) -> dict[str, np.ndarray]:
    """calib.txt -> {P0..P3, Tr}: 3x4 matrices; InputError naming the file and the missing key."""
    import pykitti.utils

    if not path.is_file():
        raise InputError("calib.txt not found", path=path)
    try:
        data = pykitti.utils.read_calib_file(str(path))
    except ValueError as exc:
        raise InputError(f"unparsable calibration ({exc})", path=path) from None
    out = {}
    for key in CALIB_KEYS:
        if key not in data:
            head = path.read_bytes()[:4]
            if head.startswith(b"\xef\xbb\xbf") or head[:2] in (b"\xff\xfe", b"\xfe\xff"):
                raise InputError("starts with a byte-order mark (saved as 'UTF-8 with BOM' or UTF-16 by an editor); "
                                 "KITTI calibration files are plain ASCII: save it without the BOM", path=path)
            hint = " (the calib.txt inside the velodyne/colour zips lacks Tr; use data_odometry_calib.zip)" \
                if key == "Tr" else ""
            raise InputError(f"no {key} in calib.txt{hint}", path=path)
        if np.size(data[key]) != 12:
            raise InputError(f"{key} has {np.size(data[key])} values, expected 12", path=path)
        out[key] = np.reshape(data[key], (3, 4)).astype(np.float64)
        if not np.isfinite(out[key]).all() or np.abs(out[key]).max() > 1e6:
            raise InputError(f"{key} holds NaN, infinite or implausibly large (> 1e6) values", path=path)
    if abs(np.linalg.det(out["P2"][:, :3])) < 1e-9:
        raise InputError("P2's left 3x3 block is singular (not a camera projection)", path=path)
    if not is_rotation(out["Tr"][:, :3], atol=1e-4):
        raise InputError("Tr's rotation is not orthonormal", path=path)
    return out


def _homog(m34: np.ndarray) -> np.ndarray:
    return np.vstack([m34, [0.0, 0.0, 0.0, 1.0]])


def load_scan(path: Path, k: int) -> np.ndarray:
    """One velodyne .bin as (N, 4) float32, with the size checks pykitti leaves out."""
    import pykitti.utils

    if not path.is_file():
        raise InputError("missing velodyne scan", path=path, frame=k)
    size = path.stat().st_size
    if size == 0:
        raise InputError("empty velodyne scan (0 points)", path=path, frame=k)
    if size % 16:
        raise InputError(f"size {size} bytes is not a multiple of 16 (x, y, z, reflectance float32)", path=path,
                         frame=k)
    points = pykitti.utils.load_velo_scan(str(path))
    if not np.isfinite(points).all():
        raise InputError("non-finite coordinates in velodyne scan", path=path, frame=k)
    return points


def expected_image_size(p2: np.ndarray) -> tuple[int, int] | None:
    """(width, height) a rectified image of projection ``P2`` has: twice its principal point (KITTI: ~1241x376)."""
    w, h = int(round(2 * p2[0, 2])), int(round(2 * p2[1, 2]))
    return (w, h) if w > 0 and h > 0 else None


def load_image(path: Path, k: int, expected: tuple[int, int] | None = None) -> np.ndarray:
    """image_2 PNG as (H, W, 3) uint8 RGB; refused before decoding when its header is far beyond ``expected``."""
    from admbench.preprocess.readers.image_header import check_image_size

    if not path.is_file():
        raise InputError("missing image", path=path, frame=k)
    check_image_size(path, k, expected, "that calib.txt's P2 implies (twice its principal point)")
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise InputError("unreadable image", path=path, frame=k)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


@dataclass
class _Imu:
    windows: np.ndarray
    valid: np.ndarray
    reasons: list[str | None]
    source: str
    T_velo_imu: np.ndarray


class KittiSequence:
    """One KITTI odometry sequence with its raw drive's IMU and timestamps."""

    def __init__(self, odometry_root: Path, name: str, sensors: Sequence[str], raw_root: Path | None,
                 mapping: dict[str, tuple[str, int, int]], imu_source: str, allow_missing_imu: bool,
                 imu_max_gap: float, warnings: list[str], mapping_source: str = "the devkit table"):
        self.name, self.sensors, self.root = name, tuple(sensors), odometry_root
        self.mapping_source = mapping_source
        self.seq_dir = odometry_root / "sequences" / name
        if not self.seq_dir.is_dir():
            raise InputError(f"sequence {name} not found", path=self.seq_dir)
        self.calib = read_calib(self.seq_dir / "calib.txt")
        times_path, poses_path = self.seq_dir / "times.txt", odometry_root / "poses" / f"{name}.txt"
        for p in (times_path, poses_path):
            if not p.is_file():
                raise InputError("not found (poses exist for sequences 00-10 only)" if p == poses_path
                                 else "not found", path=p)
        # Parsed as pykitti.odometry does (fromstring per line; times through timedelta, i.e. to the
        # microsecond), but line by line so that a bad line is named instead of a bare ValueError.
        self.poses = check_poses(poses_path)
        odo_times = np.array([timedelta(seconds=t).total_seconds() for t in check_times(times_path)])
        if len(self.poses) != len(odo_times):
            raise InputError(f"{len(self.poses)} poses but times.txt has {len(odo_times)} lines", path=poses_path)
        bad = np.flatnonzero(np.diff(odo_times) <= 0)
        if bad.size:
            raise InputError(f"time {odo_times[bad[0] + 1]} is not after {odo_times[bad[0]]} (non-monotonic)",
                             path=times_path, line=int(bad[0]) + 2)
        self.n = len(self.poses)
        self.times, self.time_source, self.time_origin = odo_times, "times.txt", None
        self.raw: dict[str, Any] | None = None
        self.imu: _Imu | None = None
        self._open_raw(raw_root, mapping, imu_source, allow_missing_imu, imu_max_gap, warnings)

    def _open_raw(self, raw_root, mapping, imu_source, allow_missing_imu, imu_max_gap, warnings) -> None:
        want_imu = "imu" in self.sensors
        problem = None
        if self.name in NO_RAW:
            problem = f"sequence {self.name} has no raw data ({NO_RAW[self.name]})"
        elif self.name not in mapping:
            problem = f"sequence {self.name} has no entry in the odometry->raw mapping ({self.mapping_source})"
        elif raw_root is None:
            problem = "no --raw root given"
        if problem is None:
            drive, start, end = mapping[self.name]
            date = drive.split("_drive_")[0]
            sync_dir = raw_root / date / f"{drive}_sync"
            extract_dir = raw_root / date / f"{drive}_extract"
            if end - start + 1 != self.n:
                raise InputError(f"mapping ({self.mapping_source}) gives raw frames {start}-{end} ({end - start + 1}) "
                                 f"but the sequence has {self.n} poses", path=self.seq_dir)
            velo_ts = sync_dir / "velodyne_points" / "timestamps.txt"
            if not velo_ts.is_file():
                problem = f"raw sync drive timestamps not found at {velo_ts} (drive {drive} from {self.mapping_source})"
        if problem is not None:
            if want_imu and not allow_missing_imu:
                raise InputError(f"IMU requested but {problem}; pass --sensors without imu (e.g. "
                                 "--sensors lidar,rgb) or --allow-missing-imu", path=self.seq_dir)
            if want_imu:
                warnings.append(f"{self.name}: {problem}; all IMU windows invalid (--allow-missing-imu)")
                self.imu = _Imu(np.zeros((self.n, 16, 6), np.float32), np.zeros(self.n, bool),
                                [problem] * self.n, "none", np.full((4, 4), np.nan))
            return
        stamps = parse_timestamps(velo_ts)
        if len(stamps) <= end:
            raise InputError(f"{len(stamps)} timestamps, the mapping needs frame {end}", path=velo_ts)
        origin = stamps[start]
        self.times = (stamps[start:end + 1] - origin) / 1e9
        self.time_source = f"raw sync velodyne_points/timestamps.txt frames {start}-{end}"
        self.time_origin = str(np.datetime64(int(origin), "ns"))
        self.raw = {"drive": drive, "date": date, "start": start, "end": end,
                    "sync": str(sync_dir.relative_to(raw_root)), "extract": str(extract_dir.relative_to(raw_root))}
        if want_imu:
            self.imu = self._load_imu(raw_root, date, drive, sync_dir, extract_dir, origin, imu_source,
                                      imu_max_gap, warnings)

    def _load_imu(self, raw_root, date, drive, sync_dir, extract_dir, origin, imu_source, imu_max_gap,
                  warnings) -> _Imu:
        import pykitti

        oxts_dir = (extract_dir if imu_source == "extract" else sync_dir) / "oxts"
        if not (oxts_dir / "timestamps.txt").is_file():
            hint = " (the 10 Hz sync OXTS can be used with --imu-source sync)" if imu_source == "extract" else ""
            raise InputError(f"raw {imu_source} OXTS not found{hint}", path=oxts_dir)
        stamps = parse_timestamps(oxts_dir / "timestamps.txt")
        check_oxts_folder(oxts_dir)
        try:
            raw = pykitti.raw(str(raw_root), date, drive.split("_drive_")[1], dataset=imu_source)
        except (ValueError, IndexError, KeyError, FileNotFoundError, TypeError) as exc:
            raise InputError(f"cannot read raw drive with pykitti: {exc}", path=oxts_dir) from None
        if len(raw.oxts) != len(stamps):
            raise InputError(f"{len(raw.oxts)} OXTS packets but {len(stamps)} timestamps", path=oxts_dir)
        pk = [o.packet for o in raw.oxts]
        samples = np.array([[p.wx, p.wy, p.wz, p.ax, p.ay, p.az] for p in pk], dtype=np.float64)
        windows, valid, reasons = imu_windows((stamps - origin) / 1e9, samples, self.times,
                                              max_gap_periods=imu_max_gap)
        if imu_source == "sync":
            warnings.append(f"{self.name}: IMU from the 10 Hz sync OXTS (--imu-source sync), not the 100 Hz extract")
        return _Imu(windows, valid, reasons, imu_source, np.asarray(raw.calib.T_velo_imu, dtype=np.float64))

    def __len__(self) -> int:
        return self.n

    def attrs(self) -> dict[str, Any]:
        """Calibration, extrinsics, time and IMU provenance, and the paper's split of this sequence."""
        tr = _homog(self.calib["Tr"])
        out: dict[str, Any] = {"rate_hz": 10.0, "body_frame": "rectified cam0 (poses/NN.txt)",
                               "split": paper_split(self.name),
                               "T_cam0_velo": tr, "time_source": self.time_source, "time_origin": self.time_origin,
                               **{f"P{i}": self.calib[f"P{i}"] for i in range(4)}}
        p2 = self.calib["P2"]
        out["T_cam2_cam0"] = _homog(np.hstack([np.eye(3), np.linalg.solve(p2[:, :3], p2[:, 3:])]))
        if self.raw is not None:
            out["raw"] = self.raw
        if self.imu is not None:
            out["imu_source"] = self.imu.source
            out["imu_rate_hz"] = {"extract": 100.0, "sync": 10.0, "none": None}[self.imu.source]
            out["T_velo_imu"] = self.imu.T_velo_imu
            out["T_cam0_imu"] = tr @ self.imu.T_velo_imu
            out["imu_invalid_reasons"] = {str(k): r for k, r in enumerate(self.imu.reasons) if r is not None}
        return out

    def frame(self, k: int) -> RawFrame:
        frame = RawFrame(index=k, time=float(self.times[k]), pose=self.poses[k])
        if "lidar" in self.sensors:
            frame.points = load_scan(self.seq_dir / "velodyne" / f"{k:06d}.bin", k)
        if "rgb" in self.sensors:
            frame.rgb = load_image(self.seq_dir / "image_2" / f"{k:06d}.png", k, expected_image_size(self.calib["P2"]))
        if self.imu is not None:
            frame.imu, frame.imu_valid = self.imu.windows[k], bool(self.imu.valid[k])
        return frame

    def input_digest(self) -> dict[str, Any]:
        """Total size and a hash of names and sizes of this sequence's input files (cheap provenance)."""
        digest, total = hashlib.sha256(), 0
        dirs = [d for d, s in (("velodyne", "lidar"), ("image_2", "rgb")) if s in self.sensors]
        for sub in dirs:
            folder = self.seq_dir / sub
            for entry in sorted(os.scandir(folder), key=lambda e: e.name) if folder.is_dir() else []:
                size = entry.stat().st_size
                digest.update(f"{sub}/{entry.name}:{size};".encode())
                total += size
        return {"bytes": total, "names_sizes_sha256": digest.hexdigest()}


#: What `admbench synth kitti` writes beside the odometry tree it makes (ROOT/synth.yaml, ROOT/odometry/dataset).
SYNTH_MANIFEST, SYNTH_GENERATOR = "synth.yaml", "admbench synth kitti"


def recorded_by(odometry_root: Path) -> str:
    """"synthetic" for a tree `admbench synth kitti` made (its manifest two levels up names the generator), else
    "sensor": KITTI's scan correction (the HDL-64E's vertical-angle error) belongs to real scans only."""
    import yaml

    manifest = Path(odometry_root).resolve().parent.parent / SYNTH_MANIFEST
    try:
        if manifest.is_file() and manifest.stat().st_size < 1 << 20:
            doc = yaml.safe_load(manifest.read_text(encoding="utf-8"))
            if isinstance(doc, dict) and doc.get("generator") == SYNTH_GENERATOR:
                return "synthetic"
    except (OSError, ValueError, yaml.YAMLError):
        pass
    return "sensor"


def open_kitti(odometry_root: str | Path, sequences: Sequence[str] | None = None, *, raw_root: str | Path | None = None,
               sensors: Sequence[str] = KittiReader().sensors, mapping: str | Path | None = None,
               imu_source: str = IMU_DEFAULTS.kitti_source, allow_missing_imu: bool = False,
               imu_max_gap: float = IMU_DEFAULTS.max_gap) -> DatasetSpec:
    """Open KITTI odometry (`.../dataset` holding sequences/ and poses/) and, for IMU, KITTI raw."""
    root = Path(odometry_root)
    if not (root / "sequences").is_dir():
        raise InputError("not a KITTI odometry root (no sequences/ folder)", path=root)
    if imu_source not in IMU_SOURCES:
        raise InputError(f"imu source must be one of {IMU_SOURCES}, got {imu_source!r}")
    unknown = set(sensors) - {"lidar", "rgb", "imu"}
    if unknown:
        raise InputError(f"KITTI has no {', '.join(sorted(unknown))} stream (lidar, rgb, imu)")
    map_path = Path(mapping) if mapping else find_mapping(root)
    table = read_mapping(map_path) if map_path else DEVKIT_MAPPING
    if sequences is None:
        sequences = sorted(p.stem for p in (root / "poses").glob("*.txt"))
        if not sequences:
            raise InputError("no poses/NN.txt found; name the sequences explicitly", path=root / "poses")
    raw = Path(raw_root) if raw_root else None
    warnings: list[str] = []
    source = str(map_path) if map_path else "the devkit table"
    sources = [KittiSequence(root, s, list(sensors), raw, table, imu_source, allow_missing_imu, imu_max_gap,
                             warnings, source) for s in sequences]
    params = {"sensors": list(sensors), "imu_source": imu_source, "allow_missing_imu": allow_missing_imu,
              "imu_max_gap_periods": imu_max_gap, "mapping": "devkit" if map_path is None else map_path.name,
              "sequences": list(sequences)}
    attrs = {"params": params, "source": {s.name: {"odometry": f"sequences/{s.name}", "raw": s.raw,
                                                  "inputs": s.input_digest()} for s in sources},
             "licence": "KITTI: CC BY-NC-SA 3.0", "recorded": recorded_by(root)}
    inputs = [root, *([raw] if raw else []), *([map_path] if map_path else [])]
    return DatasetSpec(dataset="kitti", sources=sources, attrs=attrs, warnings=warnings, inputs=inputs)
