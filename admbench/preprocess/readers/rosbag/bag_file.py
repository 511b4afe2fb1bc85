"""Opening a ROS bag through `rosbags` and reading its messages, with a damaged or empty bag named as such.

rosbags raises its own error classes per format and silently skips some damaged records; here every such
failure becomes one `InputError` that names the bag, what was being read and the frame where known.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from admbench.errors import InputError
from admbench.preprocess.readers.rosbag.chunk_bounds import check_chunk_sizes


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.LATEST)


def open_bag(path: Path):
    from rosbags.highlevel import AnyReader

    check_chunk_sizes(path)   # before rosbags sizes an allocation by what a chunk claims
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


def topic_connections(reader, path: Path, topic: str, types: Sequence[str]):
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        present = ", ".join(f"{c.topic} ({c.msgtype})" for c in reader.connections) or "none"
        raise InputError(f"topic {topic} not in the bag; topics present: {present}", path=path)
    if conns[0].msgtype not in types:
        raise InputError(f"topic {topic} has message type {conns[0].msgtype}, expected {' or '.join(types)}",
                         path=path)
    return conns


def read_messages(reader, path: Path, conns, what: str, frame: int | None = None,
                  **window) -> Iterator[tuple[Any, int, Any]]:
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
                                     "damaged)", path=path, frame=frame)
                return
            count += 1
            conn, t, raw = item
            msg = reader.deserialize(raw, conn.msgtype)
        except InputError:
            raise
        except Exception as exc:  # noqa: BLE001 - any rosbags failure here is damaged input
            raise _read_error(path, exc, what, frame) from None
        yield conn, t, msg
