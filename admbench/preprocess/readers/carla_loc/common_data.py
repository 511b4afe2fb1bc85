"""One town's common_data.pkl: read, validated and converted to admbench conventions, shared by its sequences.

Every stream's timestamps must increase and every array be finite and plausible; the IMU's warm-up samples
are dropped, vectors and poses turned right-handed (`conventions`), rates measured from the timestamps
(`timing`), and the gyro checked against the ground truth's yaw rate (a handedness mix-up shows there).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from admbench.errors import ConfigError, InputError
from admbench.preprocess.readers.carla_loc.conventions import (
    carla_poses_to_right_handed,
    gyro_to_right_handed,
    poses_passthrough,
    vectors_to_right_handed,
    yaw_rate_agreement,
)
from admbench.preprocess.readers.carla_loc.keys import CarlaLocKeys, describe_keys
from admbench.preprocess.readers.carla_loc.options import READER
from admbench.preprocess.readers.carla_loc.timing import estimate_rate, first_non_increasing
from admbench.preprocess.readers.safe_pickle import safe_load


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


def _vector_stream(d: dict, stream: str, fields: tuple[str, str], label: str, keys: CarlaLocKeys,
                   path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two (N, 3) arrays of one stream (IMU acc/gyro, GT location/rotation) and its timestamps, of one length."""
    key = getattr(keys, stream)
    block = _get(d, key, "common_data.pkl", stream, keys, path)
    a, b = (_array(_get(block, getattr(keys, f), f"common_data[{key!r}]", f, keys, path),
                   f"{key}.{getattr(keys, f)}", path, 3) for f in fields)
    t = _timestamps(d, stream, keys, path)
    if not (len(a) == len(b) == len(t)):
        raise InputError(f"{label} lengths differ: {getattr(keys, fields[0])} {len(a)}, {getattr(keys, fields[1])} "
                         f"{len(b)}, {keys.timestamp} {len(t)}", path=path)
    return a, b, t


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
    acc, gyro, imu_t = _vector_stream(d, "imu", ("imu_acc", "imu_gyro"), "IMU", keys, path)
    if len(imu_t) <= imu_warmup + 1:
        raise InputError(f"only {len(imu_t)} IMU samples; {imu_warmup} warm-up samples are dropped", path=path)
    acc, gyro, imu_t = acc[imu_warmup:], gyro[imu_warmup:], imu_t[imu_warmup:]
    loc, rot, gt_t = _vector_stream(d, "gt", ("gt_location", "gt_rotation"), "ground-truth", keys, path)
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
