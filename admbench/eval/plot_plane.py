"""Which plane a trajectory plot shows: the ground plane, the one perpendicular to the dataset's up axis.

KITTI poses are rectified camera 0 poses (x right, y down, z forward): the ground plane is x-z.
CARLA-Loc and ROS bag stores hold vehicle poses (x forward, y left, z up, ROS REP 103): x-y.
The convention is known from the store's `dataset` attribute, which a prediction folder's completion
record reaches through its `stores`; a trajectory with no such record (a plain folder of pose files)
is shown in the plane of its two widest axes, which is the ground plane of any ground vehicle.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

from admbench.errors import ConfigError

PLANES = ("xy", "xz", "yz")
#: The world's up (or down) axis of each dataset's poses.
UP_AXIS = {"kitti": "y", "carla-loc": "z", "rosbag": "z"}
_PLANE_WITHOUT = {"x": "yz", "y": "xz", "z": "xy"}


def check_plane(plane: str | None) -> str | None:
    """``plane`` if it is one of `PLANES` (or None); a one-line error otherwise."""
    if plane is not None and plane not in PLANES:
        raise ConfigError(f"--plot-mode must be one of {', '.join(PLANES)}, got {plane!r}")
    return plane


def plane_of_dataset(dataset: str | None) -> str | None:
    """The ground plane of a dataset's pose frame, None for a dataset without a known up axis."""
    up = UP_AXIS.get(str(dataset)) if dataset is not None else None
    return _PLANE_WITHOUT[up] if up else None


def widest_plane(poses: np.ndarray) -> str:
    """The plane of the two axes along which the positions spread most (drops the flattest axis)."""
    positions = np.asarray(poses)[:, :3, 3]
    flat = int(np.argmin(np.ptp(positions, axis=0))) if len(positions) else 1
    return _PLANE_WITHOUT["xyz"[flat]]


def store_dataset(path: str | Path) -> str | None:
    """The `dataset` attribute of the admbench store at ``path`` (None where there is none to read)."""
    path = Path(path)
    if not (path / "zarr.json").is_file():
        return None
    from admbench.store import open_store

    try:
        return open_store(path, allow_incomplete=True, verify=False).attrs.get("dataset")
    except Exception:  # noqa: BLE001 - a store that cannot be read only loses its plot convention
        return None


def record_datasets(record: dict | None) -> dict[str, str]:
    """Sequence -> dataset of a prediction folder, from its completion record's `stores` (each store's own
    `dataset` entry where the record has one, else the store's attribute)."""
    out: dict[str, str] = {}
    for store in (record or {}).get("stores") or []:
        if not isinstance(store, dict):
            continue
        dataset = store.get("dataset") or store_dataset(store.get("path", ""))
        if dataset:
            out.update({str(name): dataset for name in store.get("content_hash") or {}})
    return out


def choose_planes(gt: dict, sequences: Iterable[str], datasets: dict[str, str] | None = None,
                  override: str | None = None) -> dict[str, str]:
    """Per sequence, the plotted plane: ``override`` (`--plot-mode`), else the recorded dataset's ground
    plane, else the widest plane of the ground truth."""
    check_plane(override)
    datasets = datasets or {}
    planes = {}
    for seq in sequences:
        poses = getattr(gt[seq], "poses", gt[seq])
        planes[seq] = override or plane_of_dataset(datasets.get(seq)) or widest_plane(poses)
    return planes


def axes_of(plane: str) -> tuple[int, int]:
    """Column indices of a plane's two axes (`xz` -> (0, 2))."""
    return "xyz".index(plane[0]), "xyz".index(plane[1])
