"""Reader for ROS bags (ROS1 `.bag`, ROS2 sqlite3 / mcap folders) through `rosbags`, registered as "rosbag".

One bag is one sequence (named after the bag). Frames are the LiDAR messages (sensor_msgs/PointCloud2,
header stamps must increase); IMU samples (sensor_msgs/Imu) are cut into the same 16-sample windows as
for the other readers, images (sensor_msgs/Image, mono8 / rgb8 / bgr8) and ground truth are matched to
each sweep by stamp. Ground truth comes from a topic (nav_msgs/Odometry, geometry_msgs/PoseStamped or
PoseWithCovarianceStamped) or a TUM / KITTI file; extrinsics from a YAML file (``T_body_lidar``,
``T_body_imu``, ``T_body_camera``: 4x4). Messages are read lazily, frame by frame, by their log time.
"""

from __future__ import annotations

import hashlib
import struct
from pathlib import Path
from typing import Any, Iterator, Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from admbench.config.preprocess import ImuParams, RosbagReader
from admbench.errors import ConfigError, InputError
from admbench.preprocess.base import DatasetSpec, RawFrame, register_reader
from admbench.preprocess.imu import imu_windows
from admbench.time_match import match_nearest
from admbench.yaml_io import load_yaml

POINTCLOUD = "sensor_msgs/msg/PointCloud2"
IMU = "sensor_msgs/msg/Imu"
#: The `imu` parameters a caller leaves out.
IMU_DEFAULTS = ImuParams()
IMAGE = "sensor_msgs/msg/Image"
GT_TYPES = ("nav_msgs/msg/Odometry", "geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/PoseWithCovarianceStamped")
#: PointCloud2 datatype codes -> numpy types.
_PF = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
_TIME_FIELDS = ("t", "time", "timestamp", "offset_time")
_EXTRINSIC_KEYS = ("T_body_lidar", "T_body_imu", "T_body_camera")


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.LATEST)


def _open(path: Path):
    from rosbags.highlevel import AnyReader

    try:
        reader = AnyReader([path], default_typestore=_typestore())
        reader.open()
    except Exception as exc:  # rosbags raises its own error classes per format
        empty = _no_messages(path)
        if empty:
            raise InputError(empty, path=path) from None
        raise InputError(f"cannot open as a ROS bag: {_one_line(exc)}", path=path) from None
    if reader.message_count == 0:
        reader.close()
        raise InputError("the bag holds no messages", path=path)
    return reader


def _one_line(exc: BaseException) -> str:
    return (str(exc) or type(exc).__name__).replace("\n", " ").rstrip(".")


def _no_messages(path: Path) -> str | None:
    """Why a bag that rosbags cannot open holds no messages at all (None if it has some or is not a bag).

    A recorder stopped before its first message leaves a ROS1 bag of only its header (index_pos 0, which
    rosbags reports as "not indexed") or an MCAP file of only its header records (no footer).
    """
    files = [path] if path.is_file() else sorted(path.glob("*.mcap")) + sorted(path.glob("*.bag"))
    for f in files:
        try:
            data = f.read_bytes()[:1 << 20]
            size = f.stat().st_size
        except OSError:
            return None
        if data.startswith(b"#ROSBAG V2.0\n"):
            pos = 13
            for _ in range(2):  # the bag header record: header, then its padding data
                if pos + 4 > len(data):
                    return None
                pos += 4 + struct.unpack_from("<I", data, pos)[0]
            if pos >= size:
                return "the ROS1 bag holds only its header, no messages (the recording stopped before the first one)"
            return None
        if data.startswith(b"\x89MCAP0\r\n"):
            pos, ops = 8, []
            while pos + 9 <= len(data):
                op, length = struct.unpack_from("<BQ", data, pos)
                ops.append(op)
                pos += 9 + length
            if pos >= size and not {0x05, 0x06} & set(ops):  # no message and no chunk record in the whole file
                return "the MCAP file holds no messages (the recording stopped before the first one)"
            return None
    return None


def _read_error(path: Path, exc: BaseException, what: str, frame: int | None = None) -> InputError:
    """A failure inside rosbags while reading ``what`` (a damaged chunk, a checksum mismatch, a bad record)."""
    text = _one_line(exc)
    if "checksum" in text.lower() or "crc" in text.lower():
        text += " (the chunk's CRC-32 does not match its bytes: the file is damaged)"
    return InputError(f"cannot read {what}: {text}", path=path, frame=frame)


def _stamp_ns(msg: Any) -> int:
    s = msg.header.stamp
    return int(s.sec) * 1_000_000_000 + int(s.nanosec)


def _connection(reader, path: Path, topic: str, types: Sequence[str]):
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        present = ", ".join(f"{c.topic} ({c.msgtype})" for c in reader.connections) or "none"
        raise InputError(f"topic {topic} not in the bag; topics present: {present}", path=path)
    if conns[0].msgtype not in types:
        raise InputError(f"topic {topic} has message type {conns[0].msgtype}, expected {' or '.join(types)}",
                         path=path)
    return conns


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


def _gt_pose(msg: Any, msgtype: str) -> np.ndarray:
    if msgtype == "nav_msgs/msg/Odometry" or msgtype.endswith("PoseWithCovarianceStamped"):
        return _pose_matrix(msg.pose.pose)
    return _pose_matrix(msg.pose)


def read_extrinsics(path: Path | None) -> dict[str, list]:
    """The extrinsics YAML: any of T_body_lidar, T_body_imu, T_body_camera as 4x4 nested lists."""
    if path is None:
        return {}
    path = Path(path)
    if not path.is_file():
        raise InputError("extrinsics file not found", path=path)
    data = load_yaml(path.read_bytes(), str(path), error=InputError) or {}
    out = {}
    for key, value in data.items() if isinstance(data, dict) else []:
        if key not in _EXTRINSIC_KEYS:
            raise InputError(f"unknown key {key!r}; known: {', '.join(_EXTRINSIC_KEYS)}", path=path)
        m = np.asarray(value, dtype=np.float64) if isinstance(value, list) else None
        if m is None or m.shape != (4, 4) or not np.allclose(m[3], [0, 0, 0, 1]):
            raise InputError(f"{key} must be a 4x4 matrix with last row 0 0 0 1", path=path)
        out[key] = m.tolist()
    if not isinstance(data, dict):
        raise InputError("expected a mapping of T_body_* matrices", path=path)
    return out


class BagSequence:
    """One bag: frames on the LiDAR clock; other streams matched by header stamp."""

    def __init__(self, path: Path, name: str, sensors: Sequence[str], lidar_topic: str, imu_topic: str | None,
                 camera_topic: str | None, gt_path: Path | None, gt_topic: str | None,
                 extrinsics: dict[str, list], imu_max_gap: float):
        self.path, self.name, self.sensors = path, name, tuple(sensors)
        self.topics = {"lidar": lidar_topic, "imu": imu_topic, "rgb": camera_topic, "gt": gt_topic}
        self.extrinsics = extrinsics
        self._reader = None
        reader = self._get_reader()
        self.lidar_log, stamps = self._index(reader, lidar_topic, (POINTCLOUD,))
        if len(stamps) < 2:
            raise InputError(f"topic {lidar_topic} has {len(stamps)} message(s); a sequence needs at least 2",
                             path=path)
        bad = np.flatnonzero(np.diff(stamps) <= 0)
        if bad.size:
            k = int(bad[0]) + 1
            raise InputError(f"{lidar_topic} header stamps not increasing: {stamps[k]} ns after {stamps[k - 1]} ns",
                             path=path, frame=k)
        self.origin_ns = int(stamps[0])
        self.times = (stamps - self.origin_ns) / 1e9
        period = float(np.median(np.diff(self.times)))
        self.poses = self._ground_truth(reader, gt_path, gt_topic, stamps, period)
        self.camera_log = None
        if "rgb" in self.sensors:
            if camera_topic is None:
                raise ConfigError("rgb requested but no camera topic given (--camera-topic)")
            cam_log, cam_stamps = self._index(reader, camera_topic, (IMAGE,))
            idx = match_nearest(stamps, cam_stamps, 0.5 * period * 1e9)
            if (idx < 0).any():
                k = int(np.argmax(idx < 0))
                raise InputError(f"no {camera_topic} image within {0.5 * period:.3f} s of the sweep", path=path,
                                 frame=k)
            self.camera_log = cam_log[idx]
        self.imu = None
        if "imu" in self.sensors:
            if imu_topic is None:
                raise ConfigError("imu requested but no IMU topic given (--imu-topic)")
            conns = _connection(reader, path, imu_topic, (IMU,))
            t, x = [], []
            for _, _, m in self._read(reader, conns, f"the {imu_topic} messages"):
                t.append(_stamp_ns(m))
                x.append([m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z,
                          m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z])
            t = np.asarray(t, dtype=np.int64)
            bad = np.flatnonzero(np.diff(t) <= 0)
            if bad.size:
                raise InputError(f"{imu_topic} header stamps not increasing at message {int(bad[0]) + 1}", path=path)
            self.imu = imu_windows((t - self.origin_ns) / 1e9, np.asarray(x, dtype=np.float64), self.times,
                                   max_gap_periods=imu_max_gap)

    def _get_reader(self):
        if self._reader is None:
            self._reader = _open(self.path)
        return self._reader

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_reader"] = None  # an open bag stays in its process; workers reopen it
        return state

    def _read(self, reader, conns, what: str, frame: int | None = None, **window) -> Iterator[tuple[Any, int, Any]]:
        """(connection, log time, deserialised message) of ``conns``; a damaged bag is one `InputError`.

        rosbags checks each MCAP chunk's CRC-32 where the writer stored one (a mismatch is reported here)
        and raises its own errors on truncated or malformed records; garbage that passes them fails to
        deserialise. Reading a whole topic, fewer or more messages than the bag's own count for it (its
        metadata, statistics or index) means records the reader skipped: a message whose log time lies
        outside its chunk's time range is silently left out by rosbags. All name the bag, what was being
        read and the frame where known.
        """
        it = reader.messages(connections=conns, **window)
        expected, count = sum(int(getattr(c, "msgcount", 0) or 0) for c in conns), 0
        while True:
            try:
                item = next(it, None)
                if item is None:
                    if not window and expected and count != expected:
                        raise InputError(f"cannot read {what}: the bag counts {expected} of them, {count} could be "
                                         "read (records outside their chunk's time range or index: the file is "
                                         "damaged)", path=self.path, frame=frame)
                    return
                count += 1
                conn, t, raw = item
                msg = reader.deserialize(raw, conn.msgtype)
            except InputError:
                raise
            except Exception as exc:  # noqa: BLE001 - any rosbags failure here is damaged input
                raise _read_error(self.path, exc, what, frame) from None
            yield conn, t, msg

    def _index(self, reader, topic: str, types: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """(log times, header stamps) of every message on ``topic``, both int64 ns."""
        conns = _connection(reader, self.path, topic, types)
        log, stamps = [], []
        for _, t, m in self._read(reader, conns, f"the {topic} messages"):
            log.append(t)
            stamps.append(_stamp_ns(m))
        return np.asarray(log, dtype=np.int64), np.asarray(stamps, dtype=np.int64)

    def _ground_truth(self, reader, gt_path, gt_topic, stamps: np.ndarray, period: float) -> np.ndarray:
        if (gt_path is None) == (gt_topic is None):
            raise ConfigError("give the ground truth as exactly one of --gt FILE or --gt-topic TOPIC")
        if gt_topic is not None:
            conns = _connection(reader, self.path, gt_topic, GT_TYPES)
            gt_t, gt_p = [], []
            for conn, _, m in self._read(reader, conns, f"the {gt_topic} messages"):
                gt_t.append(_stamp_ns(m))
                gt_p.append(_gt_pose(m, conn.msgtype))
            gt_t, where = np.asarray(gt_t, dtype=np.int64), f"{gt_topic} in {self.path}"
        else:
            from admbench.eval.trajectory_io import read_trajectory

            traj = read_trajectory(gt_path)
            if traj.timestamps is None:
                if len(traj.poses) != len(stamps):
                    raise InputError(f"{len(traj.poses)} poses (KITTI format, no stamps) but the bag has "
                                     f"{len(stamps)} LiDAR frames", path=gt_path)
                return np.asarray(traj.poses, dtype=np.float64)
            gt_t = np.round(np.asarray(traj.timestamps, dtype=np.float64) * 1e9).astype(np.int64)
            gt_p, where = list(traj.poses), str(gt_path)
        idx = match_nearest(stamps, gt_t, 0.5 * period * 1e9)
        if (idx < 0).any():
            k = int(np.argmax(idx < 0))
            raise InputError(f"no ground-truth pose within {0.5 * period:.3f} s of the sweep at "
                             f"{stamps[k] / 1e9:.6f} s (ground truth from {where})", path=self.path, frame=k)
        return np.stack([gt_p[i] for i in idx]).astype(np.float64)

    def __len__(self) -> int:
        return len(self.times)

    def attrs(self) -> dict[str, Any]:
        return {"frame_count": len(self), "rate_hz": round(1.0 / float(np.median(np.diff(self.times))), 6),
                "bag": self.path.name, "topics": {k: v for k, v in self.topics.items() if v},
                "time_origin_ns": self.origin_ns, "extrinsics": self.extrinsics,
                **({"T_body_lidar": self.extrinsics["T_body_lidar"]} if "T_body_lidar" in self.extrinsics else {}),
                "imu_invalid_reasons": ({str(k): r for k, r in enumerate(self.imu[2]) if r is not None}
                                        if self.imu is not None else {})}

    def _message(self, topic: str, log_ns: int, frame: int) -> Any:
        reader = self._get_reader()
        conns = [c for c in reader.connections if c.topic == topic]
        for _, _, msg in self._read(reader, conns, f"the {topic} message", frame, start=int(log_ns),
                                    stop=int(log_ns) + 1):
            return msg
        raise InputError(f"message of {topic} at log time {log_ns} ns vanished", path=self.path, frame=frame)

    def frame(self, k: int) -> RawFrame:
        frame = RawFrame(index=k, time=float(self.times[k]), pose=self.poses[k].copy())
        if "lidar" in self.sensors:
            pts, times = pointcloud_to_points(self._message(self.topics["lidar"], self.lidar_log[k], k), self.path, k)
            if len(pts) == 0:
                raise InputError("empty point cloud (0 points)", path=self.path, frame=k)
            frame.points, frame.point_times = pts, times
        if "rgb" in self.sensors:
            frame.rgb = image_to_rgb(self._message(self.topics["rgb"], self.camera_log[k], k), self.path, k)
        if self.imu is not None:
            frame.imu, frame.imu_valid = self.imu[0][k].copy(), bool(self.imu[1][k])
        return frame


@register_reader("rosbag")
def open_rosbag(bags: Sequence[str | Path], *, lidar_topic: str = RosbagReader().lidar_topic, imu_topic: str | None = None,
                camera_topic: str | None = None, gt_path: str | Path | None = None, gt_topic: str | None = None,
                extrinsics: str | Path | None = None, sensors: Sequence[str] | None = None,
                names: Sequence[str] | None = None, imu_max_gap: float = IMU_DEFAULTS.max_gap) -> DatasetSpec:
    """Open ROS1 / ROS2 bags, one sequence each; ``sensors`` default: lidar plus what has a topic."""
    paths = [Path(b) for b in ([bags] if isinstance(bags, (str, Path)) else bags)]
    if not paths:
        raise ConfigError("give at least one bag")
    for p in paths:
        if not p.exists():
            raise InputError("bag not found", path=p)
    if sensors is None:
        sensors = ["lidar"] + (["rgb"] if camera_topic else []) + (["imu"] if imu_topic else [])
    unknown = set(sensors) - {"lidar", "rgb", "imu"}
    if unknown:
        raise ConfigError(f"a bag reader delivers lidar, rgb and imu, not {', '.join(sorted(unknown))}")
    names = list(names) if names else [p.stem if p.is_file() else p.name for p in paths]
    if len(names) != len(paths) or len(set(names)) != len(names):
        raise ConfigError(f"sequence names {names} must be unique, one per bag")
    ext = read_extrinsics(Path(extrinsics) if extrinsics else None)
    warnings = [] if ext else ["no --extrinsics file: no sensor extrinsics stored (LiDAR frame taken as body frame)"]
    sources = [BagSequence(p, n, sensors, lidar_topic, imu_topic, camera_topic, Path(gt_path) if gt_path else None,
                           gt_topic, ext, imu_max_gap) for p, n in zip(paths, names)]
    digest = hashlib.sha256()
    for p in paths:
        for f in sorted([p] if p.is_file() else p.rglob("*")):
            if f.is_file():
                digest.update(f"{f.name}:{f.stat().st_size};".encode())
    params = {"lidar_topic": lidar_topic, "imu_topic": imu_topic, "camera_topic": camera_topic,
              "gt": str(gt_path) if gt_path else None, "gt_topic": gt_topic, "sensors": list(sensors),
              "imu_max_gap": imu_max_gap, "extrinsics": ext}
    attrs = {"params": params, "bags": [str(p) for p in paths],
             "inputs": {"names_sizes_sha256": digest.hexdigest()}}
    inputs = [*paths, *([Path(gt_path)] if gt_path else []), *([Path(extrinsics)] if extrinsics else [])]
    return DatasetSpec(dataset="rosbag", sources=sources, attrs=attrs, warnings=warnings, inputs=inputs)
