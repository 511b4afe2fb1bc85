"""Reader for the CARLA-Loc raw layout (``<root>/<Town>/common_data.pkl`` + per-frame pickles and images).

Layout and its unknowns: ``shared/datasets/carla_loc_format.md`` and ``data_cards/carla_loc.md``. Keys that
no public code documents (ground truth, radar) are configurable (`CarlaLocKeys`, defaults = what
``admbench synth carla-loc`` writes); a missing key is reported with the keys that exist and the CLI
option that maps them. Everything is converted to admbench conventions on read (`carla_conventions`):
right-handed frames, IMU warm-up samples 0-1 dropped, rates measured from the timestamps, streams
matched on the common simulation clock, ground-truth poses rebased so the first frame is the identity.

One sequence (store group ``Town/Weather/dynamics``) per town × weather × dynamics found on disk; the
paper's split (train: every town but Town05, test: Town05) is recorded per group and in the dataset
attributes, and checked for leakage.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Sequence

import cv2
import numpy as np

from admbench.config.preprocess import DYNAMICS, WEATHERS, CarlaLocReader
from admbench.errors import AdmbenchError, ConfigError, InputError
from admbench.preprocess.base import SENSORS, DatasetSpec, RawFrame, register_reader
from admbench.preprocess.carla_conventions import (carla_poses_to_right_handed, gyro_to_right_handed,
                                                   poses_passthrough, radar_to_right_handed, rebase,
                                                   vectors_to_right_handed, yaw_rate_agreement)
from admbench.preprocess.carla_lidar import estimate_lidar_geometry
from admbench.preprocess.carla_timing import estimate_rate, first_non_increasing
from admbench.preprocess.image_header import check_image_size, image_size
from admbench.preprocess.imu import N_SAMPLES, imu_windows
from admbench.preprocess.safe_pickle import safe_load
from admbench.time_match import match_nearest
from admbench.yaml_io import load_yaml

TOWNS = ("Town01", "Town02", "Town03", "Town04", "Town05", "Town06", "Town07", "Town10HD")
#: The reader's options a caller leaves out (`admbench.config.preprocess.CarlaLocReader`).
READER = CarlaLocReader()
TEST_TOWNS = READER.test_towns


@dataclass(frozen=True)
class CarlaLocKeys:
    """Where each stream lives: keys in common_data.pkl and folder names. CLI: ``--key FIELD=NAME``."""

    imu: str = "imu"
    imu_acc: str = "acc"
    imu_gyro: str = "gyro"
    lidar: str = "lidar"
    cam_left: str = "cam_left"
    radar: str = "radar"
    gt: str = "gt"
    gt_location: str = "location"
    gt_rotation: str = "rotation"
    timestamp: str = "timestamp"
    lidar_dir: str = "lidar"
    radar_dir: str = "radar"
    camera_dir: str = "stereo_l"

    #: the dedicated CLI option of each field (others: --key FIELD=NAME)
    OPTIONS = {"imu": "--imu-key", "lidar": "--lidar-key", "cam_left": "--cam-key", "radar": "--radar-key",
               "gt": "--gt-key", "lidar_dir": "--lidar-dir", "radar_dir": "--radar-dir",
               "camera_dir": "--camera-dir"}

    @classmethod
    def from_mapping(cls, mapping: dict[str, str]) -> "CarlaLocKeys":
        names = {f.name for f in fields(cls)}
        bad = sorted(set(mapping) - names)
        if bad:
            raise ConfigError(f"unknown CARLA-Loc key field(s) {', '.join(bad)}; known: {', '.join(sorted(names))}")
        return cls(**mapping)

    def option(self, name: str) -> str:
        return f"{self.OPTIONS[name]} NAME" if name in self.OPTIONS else f"--key {name}=NAME"


def describe_keys(obj: Any, depth: int = 0) -> str:
    """Nested keys with shapes and dtypes, e.g. ``imu{acc(1000,3)float64, ...}``, for reports and errors."""
    if isinstance(obj, dict):
        if depth > 3:
            return "{...}"
        return "{" + ", ".join(f"{k}{describe_keys(v, depth + 1)}" for k, v in obj.items()) + "}"
    if isinstance(obj, np.ndarray):
        return f"{obj.shape}{obj.dtype}".replace(" ", "")
    if isinstance(obj, (list, tuple)):
        return f"[{len(obj)}]"
    return f":{type(obj).__name__}"


def sorted_frame_files(folder: Path, suffixes: Sequence[str]) -> list[Path]:
    """Files of ``folder`` ordered by the first integer in the name (the CARLA-Loc scripts' rule)."""
    numbered = []
    for p in folder.iterdir():
        if p.is_file() and p.suffix.lower() in suffixes:
            m = re.search(r"\d+", p.name)
            if m:
                numbered.append((int(m.group()), p))
    numbered.sort(key=lambda t: t[0])
    for (a, pa), (b, pb) in zip(numbered, numbered[1:]):
        if a == b:
            raise InputError(f"two frame files share the number {a}: {pa.name} and {pb.name}", path=folder)
    return [p for _, p in numbered]


def _child_dirs(folder: Path) -> str:
    names = sorted(p.name for p in folder.iterdir() if p.is_dir()) if folder.is_dir() else []
    return ", ".join(names) or "none"


@dataclass
class TownData:
    """One town's common_data.pkl, validated and converted (shared by its six sequences)."""

    town: str
    path: Path
    imu_time: np.ndarray
    imu: np.ndarray  #: (N, 6) [wx, wy, wz, ax, ay, az] right-handed
    stream_time: dict[str, np.ndarray]
    gt_time: np.ndarray
    gt_poses: np.ndarray  #: (N, 4, 4) right-handed T_world_body in the UE world frame (not rebased)
    rates: dict[str, float]
    layout: str  #: nested keys, reported in the summary
    handedness: dict[str, Any] = field(default_factory=dict)


def _get(d: Any, key: str, where: str, field_name: str, keys: CarlaLocKeys, path: Path) -> Any:
    if not isinstance(d, dict) or key not in d:
        present = describe_keys(d) if isinstance(d, dict) else f"a {type(d).__name__}, not a dict"
        raise InputError(f"no key {key!r} in {where} (needed for {field_name}); present: {present}; "
                         f"map it with {keys.option(field_name)}", path=path)
    return d[key]


def _array(v: Any, name: str, path: Path, cols: int | None) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} is not numeric ({type(v).__name__})", path=path) from None
    want = (cols is None and a.ndim == 1) or (cols is not None and a.ndim == 2 and a.shape[1] == cols)
    if not want:
        raise InputError(f"{name} has shape {a.shape}, expected {'(N,)' if cols is None else f'(N, {cols})'}",
                         path=path)
    bad = np.nonzero(~np.isfinite(a).reshape(len(a), -1).all(axis=1))[0]
    if bad.size:
        raise InputError(f"{name} has a non-finite value (NaN/inf) at sample {int(bad[0])} "
                         f"({bad.size} bad samples)", path=path)
    huge = np.nonzero((np.abs(a) > 1e9).reshape(len(a), -1).any(axis=1))[0]
    if huge.size:  # no CARLA stamp, coordinate or IMU reading is this large; float32 storage would overflow
        raise InputError(f"{name} has an implausibly large value (> 1e9) at sample {int(huge[0])}", path=path)
    return a


def _timestamps(d: Any, stream: str, keys: CarlaLocKeys, path: Path) -> np.ndarray:
    key = getattr(keys, stream)
    t = _array(_get(_get(d, key, "common_data.pkl", stream, keys, path), keys.timestamp, f"common_data[{key!r}]",
                    "timestamp", keys, path), f"{key}.{keys.timestamp}", path, None)
    i = first_non_increasing(t)
    if i is not None:
        raise InputError(f"{key}.{keys.timestamp} does not increase at sample {i} ({t[i - 1]} -> {t[i]})", path=path)
    return t


def load_town(root: Path, town: str, keys: CarlaLocKeys, streams: Sequence[str], *,
              imu_warmup: int = READER.imu_warmup, input_handedness: str = READER.input_handedness,
              flip_gyro: bool = False, handedness_check: str = READER.handedness_check,
              warnings: list[str] | None = None) -> TownData:
    """Read, validate and convert one town's common_data.pkl."""
    path = root / town / "common_data.pkl"
    if not path.is_file():
        raise InputError("missing common_data.pkl (every CARLA-Loc town folder has one)", path=path)
    d = safe_load(path)
    if not isinstance(d, dict):
        raise InputError(f"common_data.pkl holds a {type(d).__name__}, expected a dict of streams", path=path)
    imu_d = _get(d, keys.imu, "common_data.pkl", "imu", keys, path)
    acc = _array(_get(imu_d, keys.imu_acc, f"common_data[{keys.imu!r}]", "imu_acc", keys, path),
                 f"{keys.imu}.{keys.imu_acc}", path, 3)
    gyro = _array(_get(imu_d, keys.imu_gyro, f"common_data[{keys.imu!r}]", "imu_gyro", keys, path),
                  f"{keys.imu}.{keys.imu_gyro}", path, 3)
    imu_t = _timestamps(d, "imu", keys, path)
    if not (len(acc) == len(gyro) == len(imu_t)):
        raise InputError(f"IMU lengths differ: {keys.imu_acc} {len(acc)}, {keys.imu_gyro} {len(gyro)}, "
                         f"{keys.timestamp} {len(imu_t)}", path=path)
    if len(imu_t) <= imu_warmup + 1:
        raise InputError(f"only {len(imu_t)} IMU samples; {imu_warmup} warm-up samples are dropped", path=path)
    acc, gyro, imu_t = acc[imu_warmup:], gyro[imu_warmup:], imu_t[imu_warmup:]
    gt_d = _get(d, keys.gt, "common_data.pkl", "gt", keys, path)
    loc = _array(_get(gt_d, keys.gt_location, f"common_data[{keys.gt!r}]", "gt_location", keys, path),
                 f"{keys.gt}.{keys.gt_location}", path, 3)
    rot = _array(_get(gt_d, keys.gt_rotation, f"common_data[{keys.gt!r}]", "gt_rotation", keys, path),
                 f"{keys.gt}.{keys.gt_rotation}", path, 3)
    gt_t = _timestamps(d, "gt", keys, path)
    if not (len(loc) == len(rot) == len(gt_t)):
        raise InputError(f"ground-truth lengths differ: {keys.gt_location} {len(loc)}, {keys.gt_rotation} "
                         f"{len(rot)}, {keys.timestamp} {len(gt_t)}", path=path)
    if input_handedness == "left":
        acc, gyro = vectors_to_right_handed(acc), gyro_to_right_handed(gyro)
        poses = carla_poses_to_right_handed(loc, rot)
    elif input_handedness == "right":
        poses = poses_passthrough(loc, rot)
    else:
        raise ConfigError(f"--input-handedness must be 'left' or 'right', not {input_handedness!r}")
    if flip_gyro:
        gyro = gyro * np.array([-1.0, 1.0, -1.0])
    stream_time = {"lidar": _timestamps(d, "lidar", keys, path)}
    if "rgb" in streams:
        stream_time["rgb"] = _timestamps(d, "cam_left", keys, path)
    if "radar" in streams:
        stream_time["radar"] = _timestamps(d, "radar", keys, path)
    rates = {"imu": estimate_rate(imu_t), "gt": estimate_rate(gt_t),
             **{s: estimate_rate(t) for s, t in stream_time.items()}}
    town_data = TownData(town=town, path=path, imu_time=imu_t, imu=np.concatenate([gyro, acc], axis=1),
                         stream_time=stream_time, gt_time=gt_t, gt_poses=poses, rates=rates, layout=describe_keys(d))
    town_data.handedness = _check_handedness(town_data, handedness_check, input_handedness, flip_gyro, warnings)
    return town_data


def _check_handedness(td: TownData, mode: str, input_handedness: str, flip_gyro: bool,
                      warnings: list[str] | None) -> dict[str, Any]:
    if mode not in ("error", "warn", "off"):
        raise ConfigError(f"--handedness-check must be error, warn or off, not {mode!r}")
    info: dict[str, Any] = {"input_handedness": input_handedness, "flip_gyro": flip_gyro, "check": mode}
    if mode == "off":
        return info
    res = yaw_rate_agreement(td.imu_time, td.imu[:, :3], td.gt_time, td.gt_poses)
    info.update(correlation=res.correlation, max_gt_yaw_rate=res.max_gt_yaw_rate, conclusive=res.conclusive)
    if not res.conclusive:
        msg = (f"{td.town}: handedness self-check inconclusive: the ground truth never turns faster than "
               f"{res.max_gt_yaw_rate:.3f} rad/s")
        if warnings is not None:
            warnings.append(msg)
    elif not res.agrees:
        msg = (f"gyro yaw rate and ground-truth yaw rate disagree in sign (correlation {res.correlation:+.2f}): "
               "one of the two streams is stored in another handedness. Pass --flip-gyro if the gyro is the odd "
               "one out, or --handedness-check warn to continue anyway")
        if mode == "error":
            raise InputError(msg, path=td.path)
        if warnings is not None:
            warnings.append(f"{td.town}: {msg}")
    return info


def _lidar_points(path: Path, input_handedness: str, frame: int) -> np.ndarray:
    a = safe_load(path)
    if not isinstance(a, np.ndarray) or a.ndim != 2 or a.shape[1] not in (3, 4):
        shape = a.shape if isinstance(a, np.ndarray) else type(a).__name__
        raise InputError(f"LiDAR scan has shape {shape}, expected (N, 4) x, y, z, intensity (or (N, 3))",
                         path=path, frame=frame)
    a = a.astype(np.float32)
    if not np.isfinite(a).all():
        raise InputError("LiDAR scan has non-finite values", path=path, frame=frame)
    return vectors_to_right_handed(a) if input_handedness == "left" else a


def _radar_detections(path: Path, input_handedness: str, frame: int) -> np.ndarray:
    a = safe_load(path)
    if isinstance(a, np.ndarray) and a.size == 0:
        return np.zeros((0, 4), np.float32)
    if not isinstance(a, np.ndarray) or a.ndim != 2 or a.shape[1] != 4:
        shape = a.shape if isinstance(a, np.ndarray) else type(a).__name__
        raise InputError(f"radar frame has shape {shape}, expected (M, 4) velocity, azimuth, altitude, depth",
                         path=path, frame=frame)
    a = a.astype(np.float32)
    if not np.isfinite(a).all():
        raise InputError("radar frame has non-finite values", path=path, frame=frame)
    return radar_to_right_handed(a) if input_handedness == "left" else a


class CarlaLocSequence:
    """One town × weather × dynamics sequence; frames = LiDAR sweeps matched to the other streams."""

    def __init__(self, root: Path, town: TownData, weather: str, dynamics: str, sensors: Sequence[str],
                 keys: CarlaLocKeys, split: str, count_mismatch: str, input_handedness: str,
                 extrinsics: dict[str, Any], warnings: list[str], camera_size: tuple[int, int] | None = None):
        self.name = f"{town.town}/{weather}/{dynamics}"
        self.sensors = tuple(sensors)
        self.root, self.town, self.weather, self.dynamics = root, town, weather, dynamics
        self.split, self.input_handedness, self.extrinsics = split, input_handedness, extrinsics
        tdir = root / town.town
        wdir = tdir / weather / dynamics
        weather_lidar = wdir / keys.lidar_dir
        self.lidar_dir = weather_lidar if weather_lidar.is_dir() else tdir / keys.lidar_dir / dynamics
        if not self.lidar_dir.is_dir():
            raise InputError(f"no LiDAR folder for {dynamics} (looked for {weather_lidar.relative_to(root)} and "
                             f"{(tdir / keys.lidar_dir / dynamics).relative_to(root)}); folders in {town.town}: "
                             f"{_child_dirs(tdir)}; map it with {keys.option('lidar_dir')}", path=tdir)
        self.lidar_source = "weather" if self.lidar_dir == weather_lidar else "shared"
        files = {"lidar": sorted_frame_files(self.lidar_dir, (".pkl", ".pickle"))}
        if "rgb" in sensors:
            cdir = wdir / keys.camera_dir
            if not cdir.is_dir():
                raise InputError(f"no camera folder {keys.camera_dir!r}; folders here: {_child_dirs(wdir)}; map it "
                                 f"with {keys.option('camera_dir')}", path=wdir)
            files["rgb"] = sorted_frame_files(cdir, (".png", ".jpg", ".jpeg", ".bmp"))
        if "radar" in sensors:
            rdir = tdir / keys.radar_dir / dynamics
            if not rdir.is_dir():
                raise InputError(f"no radar folder {keys.radar_dir}/{dynamics}; folders in {town.town}: "
                                 f"{_child_dirs(tdir)}; map it with {keys.option('radar_dir')} or leave radar out "
                                 "with --sensors", path=tdir)
            files["radar"] = sorted_frame_files(rdir, (".pkl", ".pickle"))
        self.files: dict[str, list[Path]] = {}
        times: dict[str, np.ndarray] = {}
        for stream, fl in files.items():
            t = town.stream_time[stream]
            folder = (self.lidar_dir if stream == "lidar" else fl[0].parent if fl else None)
            if len(fl) != len(t):
                msg = (f"{len(fl)} {stream} files but {len(t)} timestamps in common_data.pkl "
                       f"({getattr(keys, {'lidar': 'lidar', 'rgb': 'cam_left', 'radar': 'radar'}[stream])}"
                       f".{keys.timestamp})")
                if count_mismatch == "error" or min(len(fl), len(t)) == 0:
                    raise InputError(msg + "; pass --count-mismatch trim to use the first min(files, timestamps)",
                                     path=folder or wdir)
                warnings.append(f"{self.name}: {msg}; trimmed to {min(len(fl), len(t))}")
            n = min(len(fl), len(t))
            self.files[stream], times[stream] = fl[:n], t[:n]
        lidar_t = times["lidar"]
        lidar_dt = 1.0 / town.rates["lidar"] if town.rates["lidar"] > 0 else np.inf
        match = {}
        keep = np.ones(len(lidar_t), dtype=bool)
        for stream in [s for s in ("rgb", "radar") if s in sensors]:
            sdt = 1.0 / town.rates[stream] if town.rates[stream] > 0 else np.inf
            match[stream] = match_nearest(lidar_t, times[stream], 0.5 * min(lidar_dt, sdt))
            keep &= match[stream] >= 0
        gt_dt = 1.0 / town.rates["gt"] if town.rates["gt"] > 0 else np.inf
        match["gt"] = match_nearest(lidar_t, town.gt_time, 0.5 * min(lidar_dt, gt_dt))
        keep &= match["gt"] >= 0
        if not keep.any():
            raise InputError("no LiDAR sweep has a matching sample of every requested stream on the common clock",
                             path=self.lidar_dir)
        self.dropped = int((~keep).sum())
        if self.dropped:
            warnings.append(f"{self.name}: {self.dropped} LiDAR sweeps without a matching "
                            f"{'/'.join(['gt'] + [s for s in match if s != 'gt'])} sample were left out")
        self.lidar_index = np.nonzero(keep)[0]
        self.times = lidar_t[keep]
        self.match = {s: m[keep] for s, m in match.items()}
        poses = town.gt_poses[self.match["gt"]]
        self.poses = rebase(poses)
        self.origin = poses[0]
        self.imu_windows, self.imu_valid, _ = imu_windows(town.imu_time, town.imu, self.times, N_SAMPLES)
        self.camera_size, self.camera_size_source = camera_size, "of the camera in sensor_config.yaml"
        if "rgb" in self.sensors and camera_size is None:
            self.camera_size = _typical_image_size(self.files["rgb"])
            self.camera_size_source = "most of this sequence's images have"

    def __len__(self) -> int:
        return len(self.times)

    def attrs(self) -> dict[str, Any]:
        return {
            "frame_count": len(self), "town": self.town.town, "weather": self.weather, "dynamics": self.dynamics,
            "conditions": {"town": self.town.town, "weather": self.weather, "dynamics": self.dynamics},
            "split": self.split,
            "rates_hz": {k: round(v, 6) for k, v in self.town.rates.items()},
            "lidar_source": self.lidar_source, "dropped_unmatched_sweeps": self.dropped,
            "pose_frame": "right-handed (x fwd, y left, z up) vehicle = IMU pose, rebased: frame 0 = identity",
            "T_ueworld_rh_frame0": self.origin.tolist(),
            "imu_warmup_dropped": True, "handedness": self.town.handedness,
            "extrinsics": self.extrinsics,
            "sources": {s: str(fl[0].parent.relative_to(self.root)) for s, fl in self.files.items() if fl},
        }

    def frame(self, k: int) -> RawFrame:
        li = int(self.lidar_index[k])
        t = float(self.times[k])
        f = RawFrame(index=k, time=t, pose=self.poses[k].copy())
        if "lidar" in self.sensors:
            f.points = _lidar_points(self.files["lidar"][li], self.input_handedness, k)
        if "rgb" in self.sensors:
            p = self.files["rgb"][int(self.match["rgb"][k])]
            check_image_size(p, k, self.camera_size, self.camera_size_source)
            img = cv2.imread(str(p), cv2.IMREAD_COLOR)
            if img is None:
                raise InputError("cannot read image", path=p, frame=k)
            f.rgb = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
        if "radar" in self.sensors:
            f.radar = _radar_detections(self.files["radar"][int(self.match["radar"][k])], self.input_handedness, k)
        if "imu" in self.sensors:
            f.imu, f.imu_valid = self.imu_windows[k].copy(), bool(self.imu_valid[k])
        return f


def _typical_image_size(files: Sequence[Path], samples: int = 5) -> tuple[int, int] | None:
    """The median header size of a few images spread over the sequence (headers only, nothing decoded)."""
    if not files:
        return None
    picks = sorted({int(round(i)) for i in np.linspace(0, len(files) - 1, min(samples, len(files)))})
    sizes = [s for s in (image_size(files[i]) for i in picks) if s is not None]
    if not sizes:
        return None
    w, h = np.median(np.asarray(sizes), axis=0)
    return int(w), int(h)


def _camera_size(config: Any) -> tuple[int, int] | None:
    """(width, height) of the camera in sensor_config.yaml (``camera: {width, height}``), if it says."""
    cam = config.get("camera") if isinstance(config, dict) else None
    w, h = (cam.get("width"), cam.get("height")) if isinstance(cam, dict) else (None, None)
    ok = all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in (w, h))
    return (w, h) if ok else None


def _extrinsics(config: dict[str, Any] | None, path: Path, warnings: list[str]) -> dict[str, Any]:
    """Sensor poses in the vehicle frame from sensor_config.yaml, converted to right-handed 4x4.

    Each ``extrinsics.<sensor>`` is a carla.Transform in CARLA convention (m, deg), written either
    ``{x, y, z, roll, pitch, yaw}`` or ``{location: [x, y, z], rotation: [pitch, yaw, roll]}``; plain
    numbers are kept as they are; an entry in another form is reported, not guessed.
    """
    out: dict[str, Any] = {}
    ext = (config or {}).get("extrinsics") if isinstance(config, dict) else None
    if ext is None:
        return out
    if not isinstance(ext, dict):
        warnings.append(f"{path}: 'extrinsics' is a {type(ext).__name__}, not a mapping; extrinsics not stored")
        return out
    for name, e in ext.items():
        if isinstance(e, (int, float)) and not isinstance(e, bool):
            out[name] = float(e)
            continue
        try:
            if isinstance(e, dict) and "location" in e:
                loc = [float(e["location"][i]) for i in range(3)]
                rot = [float(e["rotation"][i]) for i in range(3)]
            else:
                loc = [float(e[k]) for k in ("x", "y", "z")]
                rot = [float(e.get(k, 0.0)) for k in ("pitch", "yaw", "roll")]
        except (KeyError, TypeError, IndexError, ValueError, AttributeError):
            warnings.append(f"{path}: extrinsics.{name} is neither {{x, y, z, roll, pitch, yaw}} nor "
                            "{location: [x, y, z], rotation: [pitch, yaw, roll]}; not stored")
            continue
        out[f"T_body_{name}"] = carla_poses_to_right_handed(np.array([loc]), np.array([rot]))[0].tolist()
    return out


def split_of(town: str, test_towns: Sequence[str] = TEST_TOWNS) -> str:
    return "test" if town in test_towns else "train"


def check_split_leakage(splits: dict[str, list[str]]) -> list[str]:
    """Problems if a town has sequences in more than one split (group names start with the town)."""
    seen: dict[str, set[str]] = {}
    for split, groups in splits.items():
        for g in groups:
            seen.setdefault(g.split("/")[0], set()).add(split)
    return [f"town {t} is in splits {', '.join(sorted(s))}" for t, s in sorted(seen.items()) if len(s) > 1]


@register_reader("carla-loc")
def open_carla_loc(root: str | Path, *, towns: Sequence[str] | None = None, weathers: Sequence[str] | None = None,
                   dynamics: Sequence[str] | None = None, sensors: Sequence[str] = READER.sensors,
                   keys: CarlaLocKeys | dict[str, str] | None = None, test_towns: Sequence[str] = TEST_TOWNS,
                   input_handedness: str = READER.input_handedness, flip_gyro: bool = False,
                   handedness_check: str = READER.handedness_check, imu_warmup: int = READER.imu_warmup,
                   count_mismatch: str = READER.count_mismatch, lidar_channels: int | None = None,
                   lidar_fov_up: float | None = None, lidar_fov_down: float | None = None,
                   lidar_width: int | None = None, **_ignored: Any) -> DatasetSpec:
    """Find the CARLA-Loc sequences under ``root`` and validate every town's common data."""
    root = Path(root)
    if not root.is_dir():
        raise InputError("CARLA-Loc root folder does not exist", path=root)
    keys = keys if isinstance(keys, CarlaLocKeys) else CarlaLocKeys.from_mapping(dict(keys or {}))
    bad = sorted(set(sensors) - set(SENSORS))
    if bad:
        raise ConfigError(f"unknown sensor(s) {', '.join(bad)}; known: {', '.join(SENSORS)}")
    if count_mismatch not in ("error", "trim"):
        raise ConfigError(f"--count-mismatch must be error or trim, not {count_mismatch!r}")
    present = sorted(p.name for p in root.iterdir() if p.is_dir() and (p / "common_data.pkl").is_file())
    if towns:
        missing = [t for t in towns if not (root / t).is_dir()]
        if missing:
            raise InputError(f"missing town folder(s) {', '.join(missing)}; towns present: "
                             f"{', '.join(present) or 'none'}", path=root)
        town_list = list(towns)
    else:
        town_list = present
        if not town_list:
            raise InputError(f"no <Town>/common_data.pkl under this folder (sub-folders: {_child_dirs(root)})",
                             path=root)
    warnings: list[str] = []
    sources: list[CarlaLocSequence] = []
    layouts: dict[str, str] = {}
    configs: dict[str, Any] = {}
    for town in town_list:
        td = load_town(root, town, keys, sensors, imu_warmup=imu_warmup, input_handedness=input_handedness,
                       flip_gyro=flip_gyro, handedness_check=handedness_check, warnings=warnings)
        layouts[town] = td.layout
        cfg_path = root / town / "sensor_config.yaml"
        cfg = load_yaml(cfg_path.read_bytes(), str(cfg_path), error=InputError) if cfg_path.is_file() else None
        configs[town] = cfg
        ext = _extrinsics(cfg, cfg_path, warnings)
        found = 0
        for weather in weathers or WEATHERS:
            for dyn in dynamics or DYNAMICS:
                wdir = root / town / weather / dyn
                if not wdir.is_dir():
                    asked = (weathers and not (root / town / weather).is_dir()) or (
                        dynamics and (root / town / weather).is_dir())
                    if asked:
                        raise InputError(f"missing sequence folder {weather}/{dyn}; present in {town}: "
                                         f"{_child_dirs(root / town)}", path=root / town)
                    continue
                sources.append(CarlaLocSequence(root, td, weather, dyn, sensors, keys, split_of(town, test_towns),
                                                count_mismatch, input_handedness, ext, warnings,
                                                camera_size=_camera_size(cfg)))
                found += 1
        if not found:
            raise InputError(f"no <Weather>/<static|dynamic> folders (looked for {', '.join(WEATHERS)}); "
                             f"folders present: {_child_dirs(root / town)}", path=root / town)
    splits = {"train": [s.name for s in sources if s.split == "train"],
              "test": [s.name for s in sources if s.split == "test"]}
    leaks = check_split_leakage(splits)
    if leaks:
        raise AdmbenchError("split leakage: " + "; ".join(leaks))
    lidar = _lidar_geometry(sources, configs, lidar_channels, lidar_fov_up, lidar_fov_down, lidar_width, warnings)
    params = {"towns": town_list, "weathers": list(weathers or WEATHERS), "dynamics": list(dynamics or DYNAMICS),
              "sensors": list(sensors), "keys": asdict(keys), "test_towns": list(test_towns),
              "input_handedness": input_handedness, "flip_gyro": flip_gyro, "handedness_check": handedness_check,
              "imu_warmup": imu_warmup, "count_mismatch": count_mismatch,
              "lidar_options": {"channels": lidar_channels, "fov_up": lidar_fov_up, "fov_down": lidar_fov_down,
                                "width": lidar_width}}
    attrs = {"params": params, "root": str(root),
             "licence": "CARLA-Loc: not stated in its public sources (check the dataset page); synthetic data: admbench", "inputs": _input_digest(root, sources),
             "towns": town_list, "splits": splits, "lidar_projection": lidar_projection_params(lidar),
             "split_rule": f"test: {', '.join(test_towns)} (all its conditions); train: every other town",
             "keys": {k: v for k, v in asdict(keys).items()}, "common_data_layout": layouts,
             "input_handedness": input_handedness, "imu_warmup_dropped": imu_warmup,
             "lidar_geometry": lidar, "sensor_config": configs}
    return DatasetSpec(dataset="carla-loc", sources=list(sources), attrs=attrs, warnings=warnings, inputs=[root])


def _input_digest(root: Path, sources: list[CarlaLocSequence]) -> dict[str, Any]:
    """Count, bytes and a hash of the input names and sizes (provenance; cheap: no file is read)."""
    paths = sorted({p for s in sources for fl in s.files.values() for p in fl}
                   | {s.town.path for s in sources})
    digest = hashlib.sha256()
    total = 0
    for p in paths:
        size = p.stat().st_size
        total += size
        digest.update(f"{p.relative_to(root)}:{size};".encode())
    return {"files": len(paths), "bytes": total, "names_sizes_sha256": digest.hexdigest()}


def lidar_projection_params(geometry: dict[str, Any]) -> dict[str, Any]:
    """The `lidar` transform parameters (range-image H, W, FOV in degrees) for this dataset's LiDAR."""
    return {"height": int(geometry["channels"]), "width": int(geometry["width"]),
            "fov_up_deg": float(geometry["fov_up"]), "fov_down_deg": float(geometry["fov_down"])}


def _lidar_geometry(sources: list[CarlaLocSequence], configs: dict[str, Any], channels: int | None,
                    fov_up: float | None, fov_down: float | None, width: int | None,
                    warnings: list[str]) -> dict[str, Any]:
    """Range-image H / W / FOV: CLI values win, the rest is estimated from a few clear-weather scans."""
    given = {"channels": channels, "fov_up": fov_up, "fov_down": fov_down, "width": width}
    if all(v is not None for v in given.values()):
        return {**given, "source": "options"}
    src = next((s for s in sources if s.lidar_source == "shared"), sources[0])
    n = len(src.files["lidar"])
    picks = sorted({0, n // 2, n - 1})
    est = estimate_lidar_geometry(_lidar_points(src.files["lidar"][i], src.input_handedness, i) for i in picks)
    for cfg in configs.values():
        c = ((cfg or {}).get("lidar") or {}).get("channels") if isinstance(cfg, dict) else None
        if c is not None and int(c) != est["channels"]:
            warnings.append(f"LiDAR channels estimated from the scans ({est['channels']}) differ from "
                            f"sensor_config.yaml ({c}); pass --lidar-height (= channels) to choose")
            break
    out = {k: (v if v is not None else est[k]) for k, v in given.items()}
    out["source"] = "options+estimated" if any(v is not None for v in given.values()) else "estimated"
    out["estimate"] = est
    return out
