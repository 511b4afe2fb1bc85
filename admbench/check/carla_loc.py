"""`admbench check carla-loc`: what a CARLA-Loc root holds for `admbench preprocess carla-loc`.

What the reader (`admbench.preprocess.readers.carla_loc`) needs: per town, ``<Town>/common_data.pkl`` (IMU,
ground truth and every stream's timestamps, read and validated here by the reader's own `load_town`); per
sequence ``<Town>/<Weather>/<static|dynamic>/``, its LiDAR scans (``<Weather>/<dyn>/lidar/`` or, shared by every
weather, ``<Town>/lidar/<dyn>/``), its left camera (``<Weather>/<dyn>/stereo_l/``) and the town's radar
(``<Town>/radar/<dyn>/``), as many files as common_data.pkl has timestamps. Frame files are counted by name;
no scan or image is read. CARLA-Loc is a Google Drive folder, not a set of archives: the report names the
folders and files that are missing.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

from admbench.check.files import child_folders, file_names
from admbench.check.report import Option, Problem, Report, Unit
from admbench.config.preprocess import DYNAMICS, WEATHERS
from admbench.errors import AdmbenchError, InputError
from admbench.preprocess.readers.carla_loc import TEST_TOWNS, TOWNS, CarlaLocKeys, load_town
from admbench.preprocess.readers.carla_loc.options import READER

SCANS, IMAGES = (".pkl", ".pickle"), (".png", ".jpg", ".jpeg", ".bmp")
#: A folder that looks like a town (Town01 ... Town10HD).
TOWN_NAME = re.compile(r"Town\d+\w*")
STREAM_FOLDER = {"lidar": "LiDAR", "rgb": "camera", "radar": "radar"}


def _frames(unit: Unit, folder: Path, suffixes: tuple[str, ...], stream: str, stamps: int | None,
            option: str) -> int | None:
    """Count a stream's frame files, check their numbers are distinct and their count equals the timestamps'."""
    names = file_names(folder, suffixes)
    if names is None:
        unit.add(folder, f"no {STREAM_FOLDER[stream]} folder (map another name with {option})", [stream])
        return None
    numbers = [int(m.group()) for m in (re.search(r"\d+", n) for n in names) if m]
    if len(set(numbers)) != len(numbers):
        unit.add(folder, "two frame files share a number (frames are ordered by the first number in the name)",
                 [stream], kind="damaged")
    if stamps is not None and len(numbers) != stamps:
        unit.add(folder, f"{len(numbers)} {stream} files but {stamps} timestamps in common_data.pkl",
                 [stream] if min(len(numbers), stamps) == 0 else [f"count_{stream}"], kind="mismatch")
    return len(numbers)


def _town(root: Path, town: str, keys: CarlaLocKeys, sensors: Sequence[str]) -> tuple[Unit, dict[str, int]]:
    """The town's common_data.pkl through the reader's `load_town`: problems attributed to the stream they stop."""
    unit = Unit(town, group=town, lines=[f"town {town} (paper: {'test' if town in TEST_TOWNS else 'train'})"])
    stamps: dict[str, int] = {}
    try:
        td = load_town(root, town, keys, sensors)
    except AdmbenchError:
        td = None
        for streams, tag in ((("lidar",), "base"), (("lidar", "rgb"), "rgb"), (("lidar", "radar"), "radar")):
            if tag != "base" and tag not in sensors:
                continue
            try:
                part = load_town(root, town, keys, streams)
                stamps.update({s: len(t) for s, t in part.stream_time.items()})
            except AdmbenchError as exc:
                path = getattr(exc, "path", None) or root / town / "common_data.pkl"
                unit.add(path, getattr(exc, "problem", str(exc)), [tag], kind="damaged")
                if tag == "base":
                    break
    if td is not None:
        stamps = {s: len(t) for s, t in td.stream_time.items()}
        rates = ", ".join(f"{s} {r:.0f} Hz" for s, r in td.rates.items())
        unit.lines.append(f"common_data.pkl: IMU {len(td.imu_time)} samples, GT {len(td.gt_time)}, "
                          + ", ".join(f"{s} stamps {n}" for s, n in stamps.items()) + f" ({rates})")
        unit.facts.update(imu_samples=len(td.imu_time), gt_samples=len(td.gt_time), stamps=stamps,
                          rates_hz={s: round(r, 3) for s, r in td.rates.items()})
    if not (root / town / "sensor_config.yaml").is_file():
        unit.notes.append("no sensor_config.yaml: no extrinsics stored, the LiDAR geometry is estimated from scans")
    readable = {*WEATHERS, keys.lidar_dir, keys.radar_dir, "seg_lidar"}
    unread = [d for d in child_folders(root / town) if d not in readable]
    if unread:
        unit.notes.append(f"folders the reader does not read: {', '.join(unread)} (weathers: {', '.join(WEATHERS)})")
    return unit, stamps


def _sequence(root: Path, town: str, weather: str, dyn: str, keys: CarlaLocKeys, sensors: Sequence[str],
              stamps: dict[str, int]) -> Unit:
    unit = Unit(f"{town}/{weather}/{dyn}", group=town)
    wdir = root / town / weather / dyn
    own = wdir / keys.lidar_dir
    lidar_dir = own if own.is_dir() else root / town / keys.lidar_dir / dyn
    counts = {"lidar": _frames(unit, lidar_dir, SCANS, "lidar", stamps.get("lidar"), keys.option("lidar_dir"))}
    if "rgb" in sensors:
        counts["rgb"] = _frames(unit, wdir / keys.camera_dir, IMAGES, "rgb", stamps.get("rgb"),
                                keys.option("camera_dir") + " or leave rgb out with --sensors")
    if "radar" in sensors:
        counts["radar"] = _frames(unit, root / town / keys.radar_dir / dyn, SCANS, "radar", stamps.get("radar"),
                                  keys.option("radar_dir") + " or leave radar out with --sensors")
    for p in list(unit.problems):   # a missing LiDAR folder stops the sequence whatever the sensors
        if "lidar" in p.blocks:
            unit.problems[unit.problems.index(p)] = Problem(p.path, p.message, frozenset({"base"}), p.fetch, p.kind)
    where = {"lidar": "per weather" if lidar_dir == own else "shared by the town's weathers"}
    unit.lines.append(f"sequence {unit.name}: " + ", ".join(
        f"{s} {'-' if n is None else n}" + (f" ({where[s]})" if s in where else "") for s, n in counts.items()))
    unit.facts.update(frames=counts, lidar_source="weather" if lidar_dir == own else "shared")
    return unit


def _stopped(sensors: Sequence[str], trim: bool):
    def stopped(problems: list[Problem]) -> bool:
        tags = set().union(*(p.blocks for p in problems)) if problems else set()
        counted = {"lidar", *sensors} & {"lidar", "rgb", "radar"}
        return bool(tags & ({"base", *sensors}) or (not trim and tags & {f"count_{s}" for s in counted}))
    return stopped


def _options(root: str, keys: list[str], sensors: tuple[str, ...]) -> list[Option]:
    head = ["admbench", "preprocess", "carla-loc", root, "-o", "carla.zarr", *keys]
    out = [Option(tuple(head), "", _stopped(sensors, False))]
    variants = [sensors, *(tuple(s for s in sensors if s not in drop) for drop in (("radar",), ("rgb",),
                                                                               ("rgb", "radar")))]
    for streams in dict.fromkeys(variants):
        lost = [f"no {s}" for s in sensors if s not in streams]
        arg = [] if streams == sensors else ["--sensors", ",".join(streams)]
        for trim in (False, True):
            if not arg and not trim:
                continue
            why = ", ".join([*lost, *(["counts trimmed to the shorter of files and timestamps"] if trim
                                      else [])])
            out.append(Option(tuple([*head, *arg, *(["--count-mismatch", "trim"] if trim else [])]), why,
                              _stopped(streams, trim), "trim" if trim else "streams"))
    return out


def check_carla_loc(root: str | Path, *, keys: dict[str, str] | None = None,
                    sensors: Sequence[str] = READER.sensors) -> Report:
    """Check a CARLA-Loc root (``<Town>/common_data.pkl`` folders) for `admbench preprocess carla-loc`."""
    root = Path(root)
    if not root.is_dir():
        raise InputError("no such folder", path=root)
    parsed = CarlaLocKeys.from_mapping(dict(keys or {}))
    key_args = [a for k, v in (keys or {}).items() for a in ("--key", f"{k}={v}")]
    report = Report("carla-loc", options=_options(str(root), key_args, tuple(sensors)), subset_flag="--towns")
    folders = child_folders(root)
    towns = [t for t in folders if (root / t / "common_data.pkl").is_file()]
    report.header.append(f"CARLA-Loc: {root} ({len(towns)} town(s) with a common_data.pkl)")
    for t in folders:
        if t not in towns and TOWN_NAME.fullmatch(t):
            unit = Unit(t, group=t, lines=[f"town {t}"])
            unit.add(root / t / "common_data.pkl", "not found (every town folder has one; without it preprocess "
                     "leaves the town out)", ["base"])
            report.units.append(unit)
    if not towns and not report.units:
        report.problems.append(Problem(str(root), f"no <Town>/common_data.pkl here (sub-folders: "
                                       f"{', '.join(folders) or 'none'})", frozenset({"base"})))
        return report
    absent = [t for t in TOWNS if t not in folders and t not in towns]
    if absent:
        report.notes.append(f"not here: {', '.join(absent)} (the paper tests on {', '.join(TEST_TOWNS)}, trains on "
                            "the other towns)")
    for town in towns:
        unit, stamps = _town(root, town, parsed, sensors)
        report.units.append(unit)
        found = [(w, d) for w in WEATHERS for d in DYNAMICS if (root / town / w / d).is_dir()]
        if not found:
            unit.add(root / town, f"no <Weather>/<static|dynamic> folders (weathers: {', '.join(WEATHERS)})",
                     ["base"])
        missing = [f"{w}/{d}" for w in WEATHERS for d in DYNAMICS if (w, d) not in found]
        if found and missing:
            unit.notes.append(f"sequences not here: {', '.join(missing)}")
        report.units.extend(_sequence(root, town, w, d, parsed, sensors, stamps) for w, d in found)
    return report
