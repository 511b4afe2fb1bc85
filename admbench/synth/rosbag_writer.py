"""Write a KITTI-layout dataset (synthetic or real) as ROS bags, one per sequence, through `rosbags`.

Each bag holds ``/velodyne`` (PointCloud2 x, y, z, intensity float32, the odometry scans stamped with the raw
sync velodyne times), ``/imu`` (Imu, the 100 Hz extract OXTS wx, wy, wz, ax, ay, az), ``/image_2``
(Image rgb8) and ``/gt`` (PoseStamped, poses/NN.txt). MCAP bags carry the CRC-32 of every chunk (rosbags
writes 0, "no checksum"; `fill_chunk_crcs` puts the real ones in), so a reader can tell a damaged chunk.
``extrinsics.yaml`` beside the bags holds ``T_body_lidar`` (= Tr) and ``T_body_imu`` (= Tr · T_velo_imu), so
`preprocess rosbag` rebuilds the store that `preprocess kitti` builds. Serialisation is rosbags' typestore (ROS1
Noetic / ROS2 latest).
"""

from __future__ import annotations

import shutil
import struct
import zlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from admbench.atomic import write_text_atomic
from admbench.errors import ConfigError, InputError
from admbench.ownership import MARKER, remove_owned, write_marker

FORMATS = ("rosbag1", "rosbag2", "rosbag2-mcap")
TOPICS = {"lidar": "/velodyne", "imu": "/imu", "rgb": "/image_2", "gt": "/gt"}


class _BagOut:
    """One open bag of either ROS version, with the message constructors of its typestore."""

    def __init__(self, path: Path, fmt: str):
        from rosbags.typesys import Stores, get_typestore

        self.ros1 = fmt == "rosbag1"
        self.path, self.mcap = Path(path), fmt == "rosbag2-mcap"
        self.ts = get_typestore(Stores.ROS1_NOETIC if self.ros1 else Stores.LATEST)
        if self.ros1:
            from rosbags.rosbag1 import Writer

            self.writer = Writer(path)
        else:
            from rosbags.rosbag2 import StoragePlugin, Writer

            plugin = StoragePlugin.MCAP if fmt == "rosbag2-mcap" else StoragePlugin.SQLITE3
            self.writer = Writer(path, version=9, storage_plugin=plugin)
        self.writer.open()
        self.conns: dict[str, object] = {}
        self.T = self.ts.types

    def header(self, ns: int, frame_id: str):
        stamp = self.T["builtin_interfaces/msg/Time"](sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))
        kw = {"seq": 0} if self.ros1 else {}
        return self.T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id, **kw)

    def write(self, topic: str, msgtype: str, ns: int, msg) -> None:
        if topic not in self.conns:
            self.conns[topic] = self.writer.add_connection(topic, msgtype, typestore=self.ts)
        data = self.ts.serialize_ros1(msg, msgtype) if self.ros1 else self.ts.serialize_cdr(msg, msgtype)
        self.writer.write(self.conns[topic], int(ns), data)

    def pointcloud(self, ns: int, points: np.ndarray):
        pts = np.ascontiguousarray(points[:, :4], dtype="<f4")
        field = self.T["sensor_msgs/msg/PointField"]
        fields = [field(name=n, offset=4 * i, datatype=7, count=1) for i, n in enumerate(("x", "y", "z", "intensity"))]
        return self.T["sensor_msgs/msg/PointCloud2"](
            header=self.header(ns, "velodyne"), height=1, width=len(pts), fields=fields, is_bigendian=False,
            point_step=16, row_step=16 * len(pts), data=pts.view(np.uint8).reshape(-1), is_dense=True)

    def image(self, ns: int, rgb: np.ndarray):
        h, w, _ = rgb.shape
        return self.T["sensor_msgs/msg/Image"](header=self.header(ns, "camera_2"), height=h, width=w,
                                               encoding="rgb8", is_bigendian=0, step=3 * w,
                                               data=np.ascontiguousarray(rgb, dtype=np.uint8).reshape(-1))

    def imu(self, ns: int, sample: np.ndarray):
        v3 = self.T["geometry_msgs/msg/Vector3"]
        q = self.T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
        cov = np.zeros(9)
        return self.T["sensor_msgs/msg/Imu"](
            header=self.header(ns, "imu"), orientation=q, orientation_covariance=np.r_[-1.0, cov[1:]],
            angular_velocity=v3(x=float(sample[0]), y=float(sample[1]), z=float(sample[2])),
            angular_velocity_covariance=cov, linear_acceleration=v3(x=float(sample[3]), y=float(sample[4]),
                                                                    z=float(sample[5])),
            linear_acceleration_covariance=cov)

    def pose(self, ns: int, pose: np.ndarray):
        q = Rotation.from_matrix(pose[:3, :3]).as_quat()
        p = self.T["geometry_msgs/msg/Pose"](
            position=self.T["geometry_msgs/msg/Point"](x=float(pose[0, 3]), y=float(pose[1, 3]), z=float(pose[2, 3])),
            orientation=self.T["geometry_msgs/msg/Quaternion"](x=float(q[0]), y=float(q[1]), z=float(q[2]),
                                                               w=float(q[3])))
        return self.T["geometry_msgs/msg/PoseStamped"](header=self.header(ns, "world"), pose=p)

    def close(self) -> None:
        self.writer.close()
        if self.mcap:
            for f in sorted(self.path.glob("*.mcap")):
                fill_chunk_crcs(f)


def fill_chunk_crcs(path: Path) -> int:
    """Write the CRC-32 of each chunk's uncompressed records into its header, in place; returns the chunk count.

    MCAP record: opcode (1 byte), length (uint64), body. A Chunk (0x06) body: message start and end time
    (uint64 each), uncompressed size (uint64), uncompressed CRC-32 (uint32, 0 = none), compression (string:
    uint32 length + bytes), records (uint64 length + bytes). Only uncompressed chunks (what rosbags writes
    by default) are handled; a compressed one is left without a checksum.
    """
    with open(path, "r+b") as fh:
        data = fh.read()
        if not data.startswith(b"\x89MCAP0\r\n"):
            raise ValueError(f"{path}: not an MCAP file")
        pos, chunks = 8, 0
        while pos + 9 <= len(data):
            op, length = struct.unpack_from("<BQ", data, pos)
            body = pos + 9
            if op == 0x0F:  # DataEnd: the summary section follows
                break
            if op == 0x06:
                (name_len,) = struct.unpack_from("<I", data, body + 28)
                compression = data[body + 32:body + 32 + name_len]
                start = body + 32 + name_len
                (size,) = struct.unpack_from("<Q", data, start)
                if compression == b"":
                    fh.seek(body + 24)
                    fh.write(struct.pack("<I", zlib.crc32(data[start + 8:start + 8 + size])))
                    chunks += 1
            pos = body + length
    return chunks


def _raw_imu(seq, raw_root: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Extract-OXTS stamps (ns), samples (M, 6) and T_velo_imu of a KITTI sequence's raw drive."""
    import pykitti

    from admbench.preprocess.transforms.imu import parse_timestamps

    r = seq.raw
    stamps = parse_timestamps(raw_root / r["extract"] / "oxts" / "timestamps.txt")
    raw = pykitti.raw(str(raw_root), r["date"], r["drive"].split("_drive_")[1], dataset="extract")
    samples = np.array([[p.packet.wx, p.packet.wy, p.packet.wz, p.packet.ax, p.packet.ay, p.packet.az]
                        for p in raw.oxts], dtype=np.float64)
    return stamps, samples, np.asarray(raw.calib.T_velo_imu, dtype=np.float64)


#: Ownership kind of the hidden folder a bag is written in before it is moved to its final name.
STAGE_KIND = "bag-staging"


def write_kitti_bags(odometry_root: Path, raw_root: Path, out_dir: Path, fmt: str,
                     sequences: Sequence[str] | None = None) -> list[Path]:
    """One bag per sequence in ``out_dir`` (``NN.bag`` for ROS1, folder ``NN`` for ROS2) + extrinsics.yaml."""
    from admbench.preprocess.readers.kitti import open_kitti
    from admbench.preprocess.transforms.imu import parse_timestamps

    if fmt not in FORMATS:
        raise ConfigError(f"bag format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    spec = open_kitti(odometry_root, sequences, raw_root=raw_root, sensors=("lidar", "rgb"))
    out_dir.mkdir(parents=True, exist_ok=True)
    written, extrinsics = [], {}
    for seq in spec.sources:
        if seq.raw is None:
            raise InputError(f"sequence {seq.name} has no raw drive: a bag needs its stamps and IMU", path=raw_root)
        r = seq.raw
        frame_ns = parse_timestamps(raw_root / r["sync"] / "velodyne_points" / "timestamps.txt")[
            r["start"]:r["end"] + 1]
        imu_ns, imu, t_velo_imu = _raw_imu(seq, raw_root)
        tr = np.asarray(seq.attrs()["T_cam0_velo"], dtype=np.float64)
        ext = {"T_body_lidar": tr.tolist(), "T_body_imu": (tr @ t_velo_imu).tolist()}
        if extrinsics and extrinsics != ext:
            raise InputError("sequences have different calibrations: write them to separate folders", path=raw_root)
        extrinsics = ext
        path = out_dir / (f"{seq.name}.bag" if fmt == "rosbag1" else seq.name)
        # Written under its final name inside a hidden staging folder, then moved up: a rosbag2/MCAP bag
        # names its data file after its folder, so a renamed ``00.partial/`` would keep ``00.partial.db3``.
        stage = out_dir / f".{path.name}.partial"
        remove_owned(stage, STAGE_KIND)          # a leftover of an interrupted run; refused if not ours
        write_marker(stage, STAGE_KIND)
        tmp = stage / path.name
        bag = _BagOut(tmp, fmt)
        try:
            # Messages in log-time order: a sensor's log time is its stamp (as a recorder on the sensor clock).
            events = [(int(t), 1, i) for i, t in enumerate(imu_ns)] + [(int(t), 0, k) for k, t in enumerate(frame_ns)]
            for ns, kind, i in sorted(events):
                if kind == 1:
                    bag.write(TOPICS["imu"], "sensor_msgs/msg/Imu", ns, bag.imu(ns, imu[i]))
                    continue
                frame = seq.frame(i)
                bag.write(TOPICS["lidar"], "sensor_msgs/msg/PointCloud2", ns, bag.pointcloud(ns, frame.points))
                bag.write(TOPICS["rgb"], "sensor_msgs/msg/Image", ns, bag.image(ns, frame.rgb))
                bag.write(TOPICS["gt"], "geometry_msgs/msg/PoseStamped", ns, bag.pose(ns, frame.pose))
        finally:
            bag.close()
        if path.is_dir():
            shutil.rmtree(path)
        tmp.replace(path)
        (stage / MARKER).unlink()
        stage.rmdir()
        written.append(path)
    write_text_atomic(out_dir / "extrinsics.yaml", yaml.safe_dump(extrinsics, sort_keys=False))
    return written
