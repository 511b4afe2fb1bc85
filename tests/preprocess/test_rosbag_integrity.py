"""Damaged or inconsistent bags are one-line errors naming the bag (and frame), never a store that looks fine.

MCAP chunks carry CRC-32s (the synth writer stores them; a patched chunk is refused), a bag without messages
says so, and a PointCloud2 whose layout or byte-order flag does not fit its data is refused.
"""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.synth.rosbag_writer import _BagOut, write_kitti_bags

STAMPS = [10**9 + k * 10**8 for k in range(4)]


def _ring(n: int = 400) -> np.ndarray:
    rng = np.random.default_rng(0)
    az, r = rng.uniform(-np.pi, np.pi, n), rng.uniform(3.0, 30.0, n)
    return np.stack([r * np.cos(az), r * np.sin(az), rng.uniform(-1.5, 1.0, n), rng.uniform(0, 1, n)],
                    axis=1).astype(np.float32)


def _run(bag, out, capsys, *extra):
    code = main(["preprocess", "rosbag", str(bag), "-o", str(out), "--gt-topic", "/gt", "--no-progress", "-j", "1",
                 "--lidar-height", "16", "--lidar-width", "64", *extra])
    err = capsys.readouterr().err.strip()
    return code, err


def _assert_one_line(code, err, bag, *needles):
    assert code == 2, err
    lines = [line for line in err.splitlines() if not line.startswith("warning: ")]  # a missing --extrinsics
    assert "Traceback" not in err and len(lines) == 1 and lines[0].startswith("error: "), err
    assert str(bag) in err, err
    for needle in needles:
        assert needle in err, err


@pytest.fixture(scope="module")
def mcap_bag(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("mcap")
    raw = tmp / "raw"
    assert main(["synth", "kitti", "-o", str(raw), "-s", "05", "--frames", "4", "--seed", "1", "--image-size", "64x20",
                 "--lidar-beams", "8", "--lidar-columns", "128", "--workers", "1", "--no-progress"]) == 0
    bag = write_kitti_bags(raw / "odometry" / "dataset", raw / "raw", tmp / "bags", "rosbag2-mcap")[0]
    return bag


def test_synth_mcap_chunks_carry_crcs_that_the_mcap_reader_validates(mcap_bag):
    from mcap.reader import make_reader

    (f,) = mcap_bag.glob("*.mcap")
    with open(f, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        chunks = reader.get_summary().chunk_indexes
        assert sum(1 for _ in reader.iter_messages()) == _message_count(mcap_bag) > 0
    data = f.read_bytes()
    for ci in chunks:
        (crc,) = struct.unpack_from("<I", data, ci.chunk_start_offset + 9 + 24)
        assert crc != 0


def _message_count(bag) -> int:
    import yaml

    return yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["message_count"]


def test_a_patched_chunk_is_refused_by_its_crc(mcap_bag, tmp_path, capsys):
    import shutil

    bag = tmp_path / "05"
    shutil.copytree(mcap_bag, bag)
    (f,) = bag.glob("*.mcap")
    data = bytearray(f.read_bytes())
    at = len(data) // 2  # inside the (single, large) chunk of LiDAR scans and images
    data[at:at + 4096] = np.random.default_rng(0).integers(0, 256, 4096, dtype=np.uint8).tobytes()
    f.write_bytes(bytes(data))
    out = tmp_path / "s.zarr"
    code, err = _run(bag, out, capsys, "--imu-topic", "/imu", "--camera-topic", "/image_2")
    _assert_one_line(code, err, bag, "checksum", "damaged")
    assert not (out / "zarr.json").exists()


def test_a_ros1_bag_of_only_its_header_says_it_has_no_messages(tmp_path, capsys):
    def field(name: str, value: bytes) -> bytes:
        body = name.encode() + b"=" + value
        return struct.pack("<I", len(body)) + body

    header = (field("op", b"\x03") + field("index_pos", struct.pack("<Q", 0)) +
              field("conn_count", struct.pack("<I", 0)) + field("chunk_count", struct.pack("<I", 0)))
    head = b"#ROSBAG V2.0\n" + struct.pack("<I", len(header)) + header
    pad = 4096 - len(head) - 4
    bag = tmp_path / "empty.bag"  # what `rosbag record` leaves when stopped before the first message
    bag.write_bytes(head + struct.pack("<I", pad) + b" " * pad)
    code, err = _run(bag, tmp_path / "s.zarr", capsys)
    _assert_one_line(code, err, bag, "no messages")
    assert "reindex" not in err


@pytest.mark.parametrize("fmt", ["rosbag1", "rosbag2-mcap"])
def test_a_closed_bag_without_messages_says_so(tmp_path, capsys, fmt):
    bag = tmp_path / ("e.bag" if fmt == "rosbag1" else "e")
    _BagOut(bag, fmt).close()
    code, err = _run(bag, tmp_path / "s.zarr", capsys)
    _assert_one_line(code, err, bag, "holds no messages")


def test_an_mcap_cut_after_its_header_says_it_has_no_messages(tmp_path, capsys):
    bag = tmp_path / "e"
    _BagOut(bag, "rosbag2-mcap").close()
    (f,) = bag.glob("*.mcap")
    data = f.read_bytes()
    (length,) = struct.unpack_from("<Q", data, 9)
    f.write_bytes(data[:8 + 9 + length])  # magic + Header record: a recorder killed before the first message
    code, err = _run(bag, tmp_path / "s.zarr", capsys)
    _assert_one_line(code, err, bag, "no messages")


def _cloud_bag(path, mutate):
    """A ROS1 bag of 4 sweeps whose PointCloud2 messages `mutate(msg)` edits (layout fields)."""
    bag = _BagOut(path, "rosbag1")
    pts = _ring()
    for _i, ns in enumerate(STAMPS):
        msg = bag.pointcloud(ns, pts)
        mutate(msg, bag)
        bag.write("/velodyne", "sensor_msgs/msg/PointCloud2", ns, msg)
        bag.write("/gt", "geometry_msgs/msg/PoseStamped", ns, bag.pose(ns, np.eye(4)))
    bag.close()
    return path


def _field_beyond_step(msg, bag):
    f = bag.T["sensor_msgs/msg/PointField"]
    msg.fields = [*msg.fields[:3], f(name="intensity", offset=20, datatype=7, count=1)]


def _step_zero(msg, bag):
    msg.point_step = 0


def _big_endian_flag(msg, bag):
    msg.is_bigendian = True


@pytest.mark.parametrize("mutate, needles", [
    (_field_beyond_step, ["frame 0", "field intensity at offset 20 (4 bytes) does not fit in point_step 16"]),
    (_step_zero, ["frame 0", "point_step is 0"]),
    (_big_endian_flag, ["frame 0", "is_bigendian=True but its data reads as little-endian"]),
])
def test_pointcloud_layout_that_does_not_fit_the_data_is_refused(tmp_path, capsys, mutate, needles):
    bag = _cloud_bag(tmp_path / "c.bag", mutate)
    out = tmp_path / "s.zarr"
    code, err = _run(bag, out, capsys)
    _assert_one_line(code, err, bag, *needles)
    meta = out / "zarr.json"
    assert not meta.exists() or json.loads(meta.read_text())["attributes"]["complete"] is False


def test_a_sound_pointcloud_still_reads(tmp_path, capsys):
    bag = _cloud_bag(tmp_path / "ok.bag", lambda msg, bag: None)
    code, err = _run(bag, tmp_path / "s.zarr", capsys)
    assert code == 0, err


def test_extrinsics_yaml_bomb_is_refused_in_one_line(tmp_path, capsys):
    bag = _cloud_bag(tmp_path / "ok.bag", lambda msg, bag: None)
    levels = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    levels += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 6)]
    ext = tmp_path / "extrinsics.yaml"
    ext.write_text("\n".join(levels) + "\nT_body_lidar: *a5\n")
    code, err = _run(bag, tmp_path / "s.zarr", capsys, "--extrinsics", str(ext))
    _assert_one_line(code, err, ext, "expands to more than")


def test_a_message_moved_outside_its_chunk_time_range_is_refused_not_skipped(mcap_bag, tmp_path, capsys):
    """rosbags leaves out a message whose log time lies outside its chunk's range: a store short of a sweep."""
    import shutil

    from admbench.synth.rosbag_writer import fill_chunk_crcs

    bag = tmp_path / "05"
    shutil.copytree(mcap_bag, bag)
    (f,) = bag.glob("*.mcap")
    data = bytearray(f.read_bytes())
    pos, channels, moved = 8, {}, False
    while not moved:  # the Chunk's records: Channel (id u16, schema u16, topic), Message (channel u16, seq u32, log)
        op, length = struct.unpack_from("<BQ", data, pos)
        if op == 0x06:
            (name_len,) = struct.unpack_from("<I", data, pos + 9 + 28)
            inner = pos + 9 + 32 + name_len + 8
            end = inner + struct.unpack_from("<Q", data, inner - 8)[0]
            while inner < end and not moved:
                iop, ilen = struct.unpack_from("<BQ", data, inner)
                body = inner + 9
                if iop == 0x04:
                    cid, n = struct.unpack_from("<HxxI", data, body)
                    channels[cid] = bytes(data[body + 8:body + 8 + n])
                elif iop == 0x05 and channels[struct.unpack_from("<H", data, body)[0]] == b"/velodyne":
                    (log,) = struct.unpack_from("<Q", data, body + 6)
                    struct.pack_into("<Q", data, body + 6, log - 10**9)  # a second before the chunk starts
                    moved = True
                inner = body + ilen
        pos += 9 + length
    f.write_bytes(bytes(data))
    assert fill_chunk_crcs(f) == 1  # the chunk's CRC matches its (changed) records again
    out = tmp_path / "s.zarr"
    code, err = _run(bag, out, capsys)
    _assert_one_line(code, err, bag, "the /velodyne messages", "the bag counts 4 of them, 3 could be read")
    assert not (out / "zarr.json").exists()
