"""What a bag's chunks claim to inflate to, checked before `rosbags` decompresses any of them.

`rosbags` decompresses a whole chunk in memory, sized by what the compressed data says: a 1 MB MCAP chunk
whose zstd frame claims 4 GiB is allocated at 4 GiB (and a little more is enough to exhaust a machine).
Here the record headers are walked (seeking, not reading, over their bodies) and every chunk's claimed
size — the MCAP chunk's `uncompressed_size`, the zstd / LZ4 frame's content size, a ROS1 chunk's `size`
field, a bz2 stream's actual output up to the limit — is held against `MAX_CHUNK_BYTES` first.
"""

from __future__ import annotations

import bz2
import struct
from pathlib import Path
from typing import BinaryIO

from admbench.errors import InputError

#: Bytes one chunk may inflate to. Recorders write chunks of about 1 MiB (rosbag2's MCAP default) to
#: 768 KiB (ROS1); a chunk of one 4K image per message is well under this.
MAX_CHUNK_BYTES = 256 * 2**20
_MCAP_MAGIC = b"\x89MCAP0\r\n"
_ROS1_MAGIC = b"#ROSBAG V2.0\n"
#: Bytes inflated at a time while counting a chunk's size (memory stays at this, not at the limit).
_PIECE = 16 << 20
#: Bytes of a record header field list read from a ROS1 bag (real headers are under 200 bytes).
_MAX_ROS1_HEADER = 1 << 16


def check_chunk_sizes(path: Path) -> None:
    """Raise `InputError` (naming the file and the chunk's offset) for a chunk that would inflate past the limit."""
    files = [path] if path.is_file() else sorted(path.glob("*.mcap")) + sorted(path.glob("*.bag"))
    for f in files:
        try:
            with open(f, "rb") as fh:
                magic = fh.read(13)
                if magic.startswith(_MCAP_MAGIC):
                    _check_mcap(fh, f)
                elif magic == _ROS1_MAGIC:
                    _check_ros1(fh, f)
        except OSError as exc:
            raise InputError(f"cannot read: {exc.strerror or exc}", path=f) from None


def _too_big(f: Path, offset: int, what: str, size: int) -> InputError:
    return InputError(f"the chunk at byte {offset} {what} {size} bytes, more than the limit {MAX_CHUNK_BYTES} "
                      "(a decompression bomb or a damaged file); refused before decompressing", path=f)


def _check_mcap(fh: BinaryIO, f: Path) -> None:
    size = fh.seek(0, 2)
    fh.seek(8)
    while True:
        offset = fh.tell()
        head = fh.read(9)
        if len(head) < 9:
            return
        op, length = struct.unpack("<BQ", head)
        body = offset + 9
        if body + length > size:
            return   # a record running past the end: truncated or damaged, which rosbags reports
        if op == 0x06:   # Chunk: start, end (uint64), uncompressed size (uint64), CRC (uint32), compression, records
            fixed = fh.read(32)
            if len(fixed) < 32:
                return   # truncated: rosbags reports it
            _, _, claimed, _, name_len = struct.unpack("<QQQII", fixed)
            if claimed > MAX_CHUNK_BYTES:
                raise _too_big(f, offset, "claims to inflate to", claimed)
            compression = fh.read(min(name_len, 64))
            fh.seek(body + 32 + name_len)
            (records_len,) = struct.unpack("<Q", fh.read(8) or bytes(8))
            start = fh.tell()
            frame_head = fh.read(32)
            _check_frame(f, offset, compression, frame_head, claimed, _Records(fh, start, records_len))
        elif op == 0x0F:   # DataEnd: the summary section holds no chunk
            return
        fh.seek(body + length)


def _check_frame(f: Path, offset: int, compression: bytes, head: bytes, claimed: int,
                 compression_body=None) -> None:
    """The compressed frame's own content size: what the decompressor allocates, whatever the chunk said."""
    size = None
    if compression == b"zstd":
        import zstandard

        try:
            size = zstandard.frame_content_size(head)
        except zstandard.ZstdError:
            return   # not a zstd frame: rosbags reports the damage
        if size == -1:   # no content size in the frame: inflate it here, streaming, up to the limit
            return _stream_zstd(f, offset, compression_body)
    elif compression == b"lz4":
        import lz4.frame

        try:
            size = int(lz4.frame.get_frame_info(head).get("content_size") or 0)
        except RuntimeError:
            return
    if size is not None and size > MAX_CHUNK_BYTES:
        raise _too_big(f, offset, "holds a frame that inflates to", size)
    if size and size != claimed:
        raise InputError(f"the chunk at byte {offset} says it inflates to {claimed} bytes, its {compression.decode()} "
                         f"frame to {size}: the file is damaged", path=f)


class _Records:
    """The compressed records of one chunk, read in pieces from the open file."""

    def __init__(self, fh: BinaryIO, start: int, length: int):
        self.fh, self.start, self.length = fh, start, length

    def pieces(self, size: int = 1 << 20):
        self.fh.seek(self.start)
        left = self.length
        while left > 0:
            piece = self.fh.read(min(left, size))
            if not piece:
                return
            left -= len(piece)
            yield piece

    def reader(self):
        """A file-like object over the records (what zstandard's stream reader reads from)."""
        pieces, buffer = self.pieces(), [b""]

        class _Reader:
            def read(self, size: int = -1) -> bytes:
                while size < 0 or len(buffer[0]) < size:
                    more = next(pieces, None)
                    if more is None:
                        break
                    buffer[0] += more
                take = buffer[0] if size < 0 else buffer[0][:size]
                buffer[0] = buffer[0][len(take):]
                return take

        return _Reader()


def _stream_zstd(f: Path, offset: int, records: _Records | None) -> None:
    """A zstd frame that does not say its size: inflate it in pieces of `_PIECE` (never more in memory), up to
    the limit."""
    import zstandard

    if records is None:
        return
    out = 0
    try:
        with zstandard.ZstdDecompressor().stream_reader(records.reader(), read_across_frames=True) as inflate:
            while True:
                piece = inflate.read(_PIECE)
                if not piece:
                    return
                out += len(piece)
                if out > MAX_CHUNK_BYTES:
                    raise _too_big(f, offset, "inflates to more than", MAX_CHUNK_BYTES)
    except zstandard.ZstdError:
        return   # damaged: rosbags reports it


def _ros1_fields(data: bytes) -> dict[bytes, bytes]:
    fields, pos = {}, 0
    while pos + 4 <= len(data):
        (n,) = struct.unpack_from("<I", data, pos)
        key, _, value = data[pos + 4:pos + 4 + n].partition(b"=")
        fields[key] = value
        pos += 4 + n
    return fields


def _check_ros1(fh: BinaryIO, f: Path) -> None:
    size = fh.seek(0, 2)
    fh.seek(13)
    while True:
        offset = fh.tell()
        raw = fh.read(4)
        if len(raw) < 4:
            return
        (header_len,) = struct.unpack("<I", raw)
        if header_len > _MAX_ROS1_HEADER:
            raise InputError(f"the record at byte {offset} claims a header of {header_len} bytes, more than "
                             f"{_MAX_ROS1_HEADER}: the file is damaged", path=f)
        fields = _ros1_fields(fh.read(header_len))
        raw = fh.read(4)
        if len(raw) < 4:
            return
        (data_len,) = struct.unpack("<I", raw)
        data_start = fh.tell()
        if data_start + data_len > size:
            return   # a record running past the end: rosbags reports it
        if fields.get(b"op") == b"\x05":   # Chunk: `size` is the uncompressed size
            size_field = fields.get(b"size", b"")
            claimed = struct.unpack("<I", size_field)[0] if len(size_field) == 4 else 0
            if claimed > MAX_CHUNK_BYTES:
                raise _too_big(f, offset, "claims to inflate to", claimed)
            if fields.get(b"compression") == b"bz2":   # bz2 has no size in its header: inflate up to the limit
                _check_bz2(fh, f, offset, data_len)
        fh.seek(data_start + data_len)


def _check_bz2(fh: BinaryIO, f: Path, offset: int, data_len: int) -> None:
    """Count what a bz2 chunk inflates to, in pieces of `_PIECE`, over every concatenated stream, up to the limit."""
    left, out = data_len, 0
    inflate = bz2.BZ2Decompressor()
    pending = b""
    while left > 0 or pending:
        if not pending:
            pending = fh.read(min(left, 1 << 20))
            if not pending:
                break
            left -= len(pending)
        try:
            out += len(inflate.decompress(pending, max_length=_PIECE))
            pending = b""
            while not inflate.needs_input and not inflate.eof and out <= MAX_CHUNK_BYTES:
                out += len(inflate.decompress(b"", max_length=_PIECE))
        except (OSError, ValueError):
            return   # damaged: rosbags reports it
        if out > MAX_CHUNK_BYTES:
            raise _too_big(f, offset, "inflates to more than", MAX_CHUNK_BYTES)
        if inflate.eof:   # a stream ended: what follows may be another one (bz2 files concatenate)
            pending, inflate = inflate.unused_data, bz2.BZ2Decompressor()
