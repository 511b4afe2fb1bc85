"""A bag chunk that claims to inflate past the limit is refused before anything is decompressed."""

from __future__ import annotations

import struct

import pytest
import zstandard

from admbench.cli.main import main
from admbench.preprocess.readers.rosbag import chunk_bounds
from admbench.synth.rosbag_writer import write_kitti_bags


@pytest.fixture(scope="module")
def raw(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bomb")
    assert main(["synth", "kitti", "-o", str(tmp / "raw"), "-s", "05", "--frames", "4", "--seed", "1", "--image-size",
                 "64x20", "--lidar-beams", "8", "--lidar-columns", "128", "--workers", "1", "--no-progress"]) == 0
    return tmp / "raw"


def _preprocess(bag, out, capsys):
    code = main(["preprocess", "rosbag", str(bag), "-o", str(out), "--gt-topic", "/gt", "--no-progress", "-j", "1",
                 "--lidar-height", "16", "--lidar-width", "64", "--imu-topic", "/imu"])
    return code, capsys.readouterr().err


def _first_chunk(data: bytes) -> int:
    pos = 8
    while True:
        op, length = struct.unpack_from("<BQ", data, pos)
        if op == 0x06:
            return pos
        pos += 9 + length


def _zstd_chunk(data: bytes, inflated: int, claimed: int) -> bytes:
    """The file with its first chunk replaced by one zstd frame of ``inflated`` zero bytes claiming ``claimed``."""
    at = _first_chunk(data)
    (length,) = struct.unpack_from("<Q", data, at + 1)
    start, end = struct.unpack_from("<QQ", data, at + 9)
    frame = zstandard.ZstdCompressor().compress(bytes(inflated))
    body = struct.pack("<QQQI", start, end, claimed, 0) + struct.pack("<I", 4) + b"zstd" + struct.pack(
        "<Q", len(frame)) + frame
    return data[:at] + struct.pack("<BQ", 0x06, len(body)) + body + data[at + 9 + length:]


@pytest.fixture
def mcap(raw, tmp_path):
    return write_kitti_bags(raw / "odometry" / "dataset", raw / "raw", tmp_path / "bags", "rosbag2-mcap")[0]


@pytest.mark.parametrize("claimed", ["honest", "understated"])
def test_an_mcap_chunk_that_inflates_past_the_limit_is_refused(mcap, tmp_path, capsys, monkeypatch, claimed):
    monkeypatch.setattr(chunk_bounds, "MAX_CHUNK_BYTES", 1 << 20)
    (f,) = mcap.glob("*.mcap")
    inflated = 8 << 20
    f.write_bytes(_zstd_chunk(f.read_bytes(), inflated, inflated if claimed == "honest" else 1000))
    out = tmp_path / "s.zarr"
    code, err = _preprocess(mcap, out, capsys)
    assert code == 2 and "Traceback" not in err, err
    assert str(f) in err and "decompression bomb" in err and "refused before decompressing" in err, err
    assert f"{inflated} bytes" in err
    assert not (out / "zarr.json").exists()


def test_an_mcap_chunk_whose_frame_disagrees_with_its_header_is_damaged(mcap, tmp_path, capsys):
    (f,) = mcap.glob("*.mcap")
    f.write_bytes(_zstd_chunk(f.read_bytes(), 5000, 1000))
    code, err = _preprocess(mcap, tmp_path / "s.zarr", capsys)
    assert code == 2 and "says it inflates to 1000 bytes, its zstd frame to 5000" in err, err


def test_a_sound_bag_within_the_limit_reads(mcap, tmp_path, capsys):
    code, err = _preprocess(mcap, tmp_path / "s.zarr", capsys)
    assert code == 0, err


def _ros1_chunk_size_field(data: bytes) -> int:
    """Offset of the 4-byte `size` value in the first ROS1 chunk record header."""
    pos = 13
    while True:
        (hlen,) = struct.unpack_from("<I", data, pos)
        header = data[pos + 4:pos + 4 + hlen]
        fields, k = {}, 0
        while k < hlen:
            (n,) = struct.unpack_from("<I", header, k)
            key, _, value = header[k + 4:k + 4 + n].partition(b"=")
            fields[key] = (pos + 4 + k + 4 + len(key) + 1, value)
            k += 4 + n
        if fields.get(b"op", (0, b""))[1] == b"\x05":
            return fields[b"size"][0]
        (dlen,) = struct.unpack_from("<I", data, pos + 4 + hlen)
        pos += 8 + hlen + dlen


def test_a_ros1_chunk_that_claims_too_much_is_refused(raw, tmp_path, capsys):
    bag = write_kitti_bags(raw / "odometry" / "dataset", raw / "raw", tmp_path / "bags", "rosbag1")[0]
    data = bytearray(bag.read_bytes())
    at = _ros1_chunk_size_field(bytes(data))
    data[at:at + 4] = struct.pack("<I", 4_000_000_000)
    bag.write_bytes(bytes(data))
    code, err = _preprocess(bag, tmp_path / "s.zarr", capsys)
    assert code == 2 and "claims to inflate to 4000000000 bytes" in err and "Traceback" not in err, err


def test_a_bz2_chunk_is_inflated_only_up_to_the_limit(tmp_path, monkeypatch):
    import bz2
    import io

    monkeypatch.setattr(chunk_bounds, "MAX_CHUNK_BYTES", 1 << 20)
    blob = bz2.compress(bytes(64 << 20))
    with pytest.raises(Exception, match="inflates to more than 1048576 bytes"):
        chunk_bounds._check_bz2(io.BytesIO(blob), tmp_path / "x.bag", 13, len(blob))
    small = bz2.compress(bytes(1000))
    chunk_bounds._check_bz2(io.BytesIO(small), tmp_path / "x.bag", 13, len(small))


def test_concatenated_bz2_streams_are_all_counted(tmp_path, monkeypatch):
    import bz2
    import io

    monkeypatch.setattr(chunk_bounds, "MAX_CHUNK_BYTES", 1 << 20)
    monkeypatch.setattr(chunk_bounds, "_PIECE", 1 << 16)
    blob = b"".join(bz2.compress(bytes(300_000)) for _ in range(8))   # each stream alone is under the limit
    with pytest.raises(Exception, match="inflates to more than 1048576 bytes"):
        chunk_bounds._check_bz2(io.BytesIO(blob), tmp_path / "x.bag", 13, len(blob))


def test_a_zstd_frame_without_a_size_is_inflated_in_pieces_up_to_the_limit(mcap, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(chunk_bounds, "MAX_CHUNK_BYTES", 1 << 20)
    (f,) = mcap.glob("*.mcap")
    data = f.read_bytes()
    at = _first_chunk(data)
    (length,) = struct.unpack_from("<Q", data, at + 1)
    start, end = struct.unpack_from("<QQ", data, at + 9)
    frame = zstandard.ZstdCompressor(write_content_size=False).compress(bytes(8 << 20))
    assert zstandard.frame_content_size(frame) == -1
    body = struct.pack("<QQQI", start, end, 1000, 0) + struct.pack("<I", 4) + b"zstd" + struct.pack(
        "<Q", len(frame)) + frame
    f.write_bytes(data[:at] + struct.pack("<BQ", 0x06, len(body)) + body + data[at + 9 + length:])
    code, err = _preprocess(mcap, tmp_path / "s.zarr", capsys)
    assert code == 2 and "inflates to more than 1048576 bytes" in err, err
