"""Decoding ROS messages into admbench's arrays: PointCloud2 points, Image pixels, Imu samples, poses.

Each decoder checks the message against its own layout fields before trusting the bytes, so a bad message
is one `InputError` naming the bag and frame, never a garbled array.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from admbench.errors import InputError

POINTCLOUD = "sensor_msgs/msg/PointCloud2"
IMU = "sensor_msgs/msg/Imu"
IMAGE = "sensor_msgs/msg/Image"
GT_TYPES = ("nav_msgs/msg/Odometry", "geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/PoseWithCovarianceStamped")
#: PointCloud2 datatype codes -> numpy types.
_PF = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
_TIME_FIELDS = ("t", "time", "timestamp", "offset_time")


def stamp_ns(msg: Any) -> int:
    """A message's header stamp in integer nanoseconds."""
    s = msg.header.stamp
    return int(s.sec) * 1_000_000_000 + int(s.nanosec)


def imu_sample(msg: Any) -> list[float]:
    """sensor_msgs/Imu -> [wx, wy, wz, ax, ay, az]."""
    return [msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z,
            msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z]


#: A coordinate beyond this (m) is absurd for any LiDAR (the longest-range ones reach ~2 km).
ABSURD_RANGE = 1e4
#: A point nearer than this (m) but not exactly at the origin is absurd too (byte-swapped floats land there).
ABSURD_NEAR = 1e-6


def _absurd_fraction(rec: np.ndarray, names: Sequence[str]) -> float:
    """Fraction of the finite points of ``rec`` that no sensor measures: beyond 10 km, or not 0 but within 1 µm."""
    with np.errstate(over="ignore", invalid="ignore"):
        xyz = np.stack([np.asarray(rec[n], dtype=np.float64) for n in names], axis=1)
        xyz = xyz[np.isfinite(xyz).all(axis=1)]
        r = np.sqrt(np.einsum("ij,ij->i", xyz, xyz))
    if len(r) == 0:
        return 0.0
    return float(np.mean(~np.isfinite(r) | (r > ABSURD_RANGE) | ((r > 0) & (r < ABSURD_NEAR))))


def pointcloud_to_points(msg: Any, path: Path, frame: int) -> tuple[np.ndarray, np.ndarray | None]:
    """PointCloud2 -> (N, 4) float32 x, y, z, intensity (0 where absent) and per-point times if it has them.

    The layout is checked against the data first: a positive point_step that every used field fits in,
    rows of row_step bytes, enough data; and the byte order is checked against the values, since a wrong
    ``is_bigendian`` flag turns coordinates into values beyond 10 km or within 1 µm of the sensor (a scan
    where most points read that way is refused, naming the byte order that reads it right if one does).
    """
    fields = {f.name: f for f in msg.fields}
    missing = [n for n in ("x", "y", "z") if n not in fields]
    if missing:
        raise InputError(f"PointCloud2 has no {', '.join(missing)} field (fields: {', '.join(fields)})",
                         path=path, frame=frame)
    step, width, height = int(msg.point_step), int(msg.width), int(msg.height)
    if step <= 0:
        raise InputError(f"PointCloud2 point_step is {step}; it must be the size of one point in bytes",
                         path=path, frame=frame)
    endian = ">" if msg.is_bigendian else "<"
    names, formats, offsets = [], [], []
    for f in msg.fields:
        if f.datatype not in _PF or f.count != 1:
            if f.name in ("x", "y", "z"):
                raise InputError(f"PointCloud2 field {f.name} has datatype {f.datatype} and count {f.count}; "
                                 "expected one number (datatype 1-8, count 1)", path=path, frame=frame)
            continue
        size = np.dtype(_PF[f.datatype]).itemsize
        if f.offset < 0 or f.offset + size > step:
            raise InputError(f"PointCloud2 field {f.name} at offset {f.offset} ({size} bytes) does not fit in "
                             f"point_step {step}", path=path, frame=frame)
        names.append(f.name)
        formats.append(endian + _PF[f.datatype])
        offsets.append(f.offset)
    dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": step})
    n = width * height
    data = np.asarray(msg.data, dtype=np.uint8)
    row = int(msg.row_step) if height > 1 else width * step
    if height > 1 and row < width * step:
        raise InputError(f"PointCloud2 row_step {row} is less than width {width} x point_step {step}",
                         path=path, frame=frame)
    if data.size < (height - 1) * row + width * step:
        raise InputError(f"PointCloud2 data holds {data.size} bytes, {n} points x {step} need "
                         f"{n * step}", path=path, frame=frame)
    if row != width * step:  # padded rows: drop the padding
        data = np.ascontiguousarray(np.lib.stride_tricks.as_strided(data, (height, width * step), (row, 1)))
    rec = data[:n * step].view(dtype)
    xyz = ("x", "y", "z")
    if n and all(_PF[fields[c].datatype].startswith("f") for c in xyz):
        absurd = _absurd_fraction(rec, xyz)
        if absurd > 0.5:
            other = _absurd_fraction(rec.view(dtype.newbyteorder()), xyz)
            said, flip = ("big", "little") if msg.is_bigendian else ("little", "big")
            if other < 0.1:
                raise InputError(f"PointCloud2 says is_bigendian={bool(msg.is_bigendian)} but its data reads as "
                                 f"{flip}-endian: {100 * absurd:.0f}% of the points are beyond {ABSURD_RANGE:g} m or "
                                 f"within {ABSURD_NEAR:g} m of the sensor read as {said}-endian, "
                                 f"{100 * other:.0f}% read as {flip}-endian", path=path, frame=frame)
            if absurd > 0.9:
                raise InputError(f"PointCloud2: {100 * absurd:.0f}% of the points are beyond {ABSURD_RANGE:g} m or "
                                 f"within {ABSURD_NEAR:g} m of the sensor in either byte order; the field layout "
                                 "does not describe the data", path=path, frame=frame)
    pts = np.zeros((n, 4), dtype=np.float32)
    for i, name in enumerate(("x", "y", "z", "intensity")):
        if name in rec.dtype.names:
            pts[:, i] = rec[name]
    if not np.isfinite(pts).all():
        pts = pts[np.isfinite(pts).all(axis=1)]  # NaN marks "no return" in organised clouds
        rec = rec[np.isfinite(np.stack([rec[c] for c in ("x", "y", "z")], axis=1)).all(axis=1)]
    times = next((np.asarray(rec[t], dtype=np.float64) for t in _TIME_FIELDS if t in rec.dtype.names), None)
    return pts, times


def image_to_rgb(msg: Any, path: Path, frame: int) -> np.ndarray:
    """sensor_msgs/Image -> (H, W, 3) uint8 RGB; mono8 is repeated into the three channels."""
    enc = msg.encoding.lower()
    channels = {"mono8": 1, "8uc1": 1, "rgb8": 3, "bgr8": 3, "8uc3": 3}.get(enc)
    if channels is None:
        raise InputError(f"image encoding {msg.encoding!r} not supported (mono8, rgb8, bgr8)", path=path, frame=frame)
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.asarray(msg.data, dtype=np.uint8)
    if data.size < h * step or step < w * channels:
        raise InputError(f"image data holds {data.size} bytes, {h}x{w}x{channels} with step {step} expected",
                         path=path, frame=frame)
    img = data[:h * step].reshape(h, step)[:, :w * channels].reshape(h, w, channels)
    if channels == 1:
        return np.repeat(img, 3, axis=2)
    return np.ascontiguousarray(img[..., ::-1]) if enc == "bgr8" else np.ascontiguousarray(img)


def _pose_matrix(p: Any) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat([p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]).as_matrix()
    m[:3, 3] = [p.position.x, p.position.y, p.position.z]
    return m


def gt_pose(msg: Any, msgtype: str) -> np.ndarray:
    if msgtype == "nav_msgs/msg/Odometry" or msgtype.endswith("PoseWithCovarianceStamped"):
        return _pose_matrix(msg.pose.pose)
    return _pose_matrix(msg.pose)
