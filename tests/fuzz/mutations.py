"""Seeded mutations of an input file's bytes: each is ``(data, rng, binary) -> bytes``.

`GENERIC` mutations work on lines and numeric tokens; for binary files (scans, PNGs, pickles,
checkpoints, bags) the same idea is applied to bytes or aligned float32 values, so each of them
applies to every file kind. The others aim at one format and are listed by the kinds that read it
(`FileKind.mutations`): YAML anchors and aliases that expand hugely, deep nesting, tags, text
holding Markdown / LaTeX specials and spreadsheet formulas (results specs), and MCAP bags damaged
behind a refreshed chunk CRC or outside the chunks, MCAP and ROS1 chunks claiming sizes they do not
hold and decompression bombs (zstd, bz2), store metadata (`zarr.json`) claiming huge frame counts,
shapes or shard sizes and holding sequence names that would be paths. Every mutation is deterministic
given its rng. Mutations of the workspace, the command line and the environment rather than of one
file's bytes are in `tests/fuzz/scenarios.py`.
"""

from __future__ import annotations

import bz2
import functools
import json
import random
import re
import struct
import zlib
from collections.abc import Callable

NUMBER = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
Mutation = Callable[[bytes, random.Random, bool], bytes]


def _lines(data: bytes) -> list[bytes]:
    return data.split(b"\n")


def _pick_line(lines: list[bytes], rng: random.Random) -> int:
    filled = [i for i, line in enumerate(lines) if line.strip()]
    return rng.choice(filled) if filled else 0


def truncate(data: bytes, rng: random.Random, binary: bool) -> bytes:
    return data[:rng.randrange(max(len(data), 1))]


def byte_flip(data: bytes, rng: random.Random, binary: bool) -> bytes:
    out = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        if out:
            out[rng.randrange(len(out))] ^= 1 << rng.randrange(8)
    return bytes(out)


def field_count(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """Drop or repeat one field of a line (binary: delete or insert a few bytes)."""
    if binary:
        pos, n = rng.randrange(max(len(data), 1)), rng.randint(1, 16)
        return data[:pos] + data[pos + n:] if rng.random() < 0.5 else data[:pos] + bytes(rng.randbytes(n)) + data[pos:]
    lines = _lines(data)
    i = _pick_line(lines, rng)
    fields = lines[i].split()
    if fields:
        j = rng.randrange(len(fields))
        fields = fields[:j] + fields[j + 1:] if rng.random() < 0.5 else fields[:j + 1] + fields[j:]
    lines[i] = b" ".join(fields)
    return b"\n".join(lines)


def _replace_number(data: bytes, rng: random.Random, choices: list[bytes]) -> bytes | None:
    found = list(NUMBER.finditer(data))
    if not found:
        return None
    m = rng.choice(found)
    return data[:m.start()] + rng.choice(choices) + data[m.end():]


def _set_float32(data: bytes, rng: random.Random, values: list[float]) -> bytes:
    if len(data) < 4:
        return data
    pos = rng.randrange(len(data) // 4) * 4
    return data[:pos] + struct.pack("<f", rng.choice(values)) + data[pos + 4:]


def nan_inf(data: bytes, rng: random.Random, binary: bool) -> bytes:
    if binary:
        return _set_float32(data, rng, [float("nan"), float("inf"), float("-inf")])
    out = _replace_number(data, rng, [b"nan", b"inf", b"-inf", b"NaN", b"Infinity"])
    return out if out is not None else data + b" nan"


def huge(data: bytes, rng: random.Random, binary: bool) -> bytes:
    if binary:
        return _set_float32(data, rng, [3.0e38, -3.0e38, 1e30])
    out = _replace_number(data, rng, [b"1e308", b"-1e39", b"9" * 400, b"123456789012345678901234567890"])
    return out if out is not None else data + b" 1e308"


def empty(data: bytes, rng: random.Random, binary: bool) -> bytes:
    return b""


def encoding(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """UTF-16 (with BOM), a UTF-8 BOM, or a stray Latin-1 byte."""
    choice = rng.randrange(3)
    if choice == 0:
        return data.decode("latin-1").encode("utf-16")
    if choice == 1:
        return b"\xef\xbb\xbf" + data
    pos = rng.randrange(max(len(data), 1))
    return data[:pos] + b"\xe9" + data[pos:]


def duplicate_line(data: bytes, rng: random.Random, binary: bool) -> bytes:
    if binary:
        pos, n = rng.randrange(max(len(data), 1)), rng.randint(1, 64)
        return data[:pos + n] + data[pos:pos + n] + data[pos + n:]
    lines = _lines(data)
    i = _pick_line(lines, rng)
    return b"\n".join(lines[:i + 1] + [lines[i]] + lines[i + 1:])


def reorder_lines(data: bytes, rng: random.Random, binary: bool) -> bytes:
    if binary:
        n = rng.randint(1, 64)
        if len(data) < 2 * n:
            return data[::-1]
        a, b = sorted(rng.sample(range(0, len(data) - n, n), 2)) if len(data) >= 3 * n else (0, n)
        return data[:a] + data[b:b + n] + data[a + n:b] + data[a:a + n] + data[b + n:]
    lines = _lines(data)
    filled = [i for i, line in enumerate(lines) if line.strip()]
    if len(filled) >= 2:
        i, j = rng.sample(filled, 2)
        lines[i], lines[j] = lines[j], lines[i]
    return b"\n".join(lines)


# ---------------------------------------------------------------- YAML (results specs, configs)

#: ``key: value`` where value is a plain or quoted scalar (not a nested collection, not an alias).
YAML_VALUE = re.compile(rb"(?P<key>[A-Za-z_][\w-]*):[ \t]+(?P<value>(?![\[{&*!|>])[^\n,}#]*[^\s,}#])")


def _yaml_values(data: bytes) -> list[re.Match]:
    return list(YAML_VALUE.finditer(data))


def _replace_value(data: bytes, rng: random.Random, new: bytes, prefer: bytes | None = b"method") -> bytes:
    """``data`` with one scalar value replaced by ``new`` (a ``prefer`` key's when there is one), or ``new``
    appended as a new top-level key when there is no scalar value."""
    found = _yaml_values(data)
    if not found:
        return data.rstrip(b"\n") + b"\nfuzz: " + new + b"\n"
    preferred = [m for m in found if m.group("key") == prefer]
    m = rng.choice(preferred) if preferred and rng.random() < 0.7 else rng.choice(found)
    return data[:m.start("value")] + new + data[m.end("value"):]


def _fallback_binary(data: bytes, rng: random.Random) -> bytes:
    """The binary stand-in of a text-only mutation: a slice of the file repeated many times."""
    if not data:
        return data
    pos = rng.randrange(len(data))
    block = data[pos:pos + rng.randint(1, 64)]
    return data[:pos] + block * rng.randint(2, 2000) + data[pos:]


def alias_bomb(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """Anchors of ``width`` aliases of the level below, ``levels`` deep, and one value replaced by the top
    (width**levels values: from a few thousand, which a loader may take, to billions, which it must refuse)."""
    if binary:
        return _fallback_binary(data, rng)
    width, levels = rng.randint(3, 10), rng.randint(3, 9)
    lines = [b"fuzz_a0: &fa0 [" + b", ".join([b"x"] * width) + b"]"]
    for k in range(1, levels):
        lines.append(b"fuzz_a%d: &fa%d [" % (k, k) + b", ".join([b"*fa%d" % (k - 1)] * width) + b"]")
    top = b"*fa%d" % (levels - 1)
    body = _replace_value(data, rng, top)
    return b"\n".join(lines) + b"\n" + body


def deep_nesting(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """One value nested in flow sequences or mappings, 10 to 100 000 levels deep."""
    if binary:
        return _fallback_binary(data, rng)
    depth = rng.choice([10, 200, 990, 5000, 100_000])
    if rng.random() < 0.5:
        new = b"[" * depth + b"x" + b"]" * depth
    else:
        new = b"{a: " * depth + b"x" + b"}" * depth
    return _replace_value(data, rng, new)


#: YAML tags a safe loader must refuse or turn into something that is not text, values that do not fit their
#: (explicit or implied) tag.
TAGS = [b"!!python/object/apply:os.system [\"true\"]", b"!!python/name:os.system", b"!!binary aGVsbG8=",
        b"!!timestamp 2001-12-14t21:59:43.10-05:00", b"!!set {a, b}", b"!!float nan", b"!!int 0x7fffffffffffffffff",
        b"!!str", b"!!null", b"!!omap [a: 1, b: 2]", b"!foo bar", b"!!bool yes", b"!!bool maybe", b"!!int abc",
        b"!!timestamp x", b"2026-13-45", b"!!float .", b"<<: 5"]


def yaml_tag(data: bytes, rng: random.Random, binary: bool) -> bytes:
    if binary:
        return _fallback_binary(data, rng)
    return _replace_value(data, rng, rng.choice(TAGS))


#: Characters that mean something in Markdown, LaTeX, CSV or a terminal.
SPECIALS = "|$~^&%#_{}\\*[]<>`'\",;–±\t\r\n\x0b\x0c\x00\x1b\x7f\u2028\u2029\x85 "


def _yaml_double_quoted(text: str) -> bytes:
    """``text`` as a YAML double-quoted scalar (every character that needs it escaped)."""
    out = []
    for ch in text:
        if ch in "\"\\":
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ch in "\x7f\x85\u2028\u2029":
            out.append(f"\\x{ord(ch):02x}" if ord(ch) < 0x100 else f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return ('"' + "".join(out) + '"').encode("utf-8")


def markup_text(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """A text value (a method name where there is one) of letters and Markdown / LaTeX / CSV specials,
    line breaks and control characters, as a YAML double-quoted string."""
    if binary:
        return _fallback_binary(data, rng)
    n = rng.randint(1, 24)
    text = "".join(rng.choice(SPECIALS) if rng.random() < 0.6 else rng.choice("abcXYZ09 ") for _ in range(n))
    return _replace_value(data, rng, _yaml_double_quoted(text), prefer=rng.choice([b"method", b"group"]))


#: Text that a spreadsheet runs as a formula when a CSV cell starts with it.
FORMULAS = ["=cmd|' /C calc'!A0", "+1+1", "-2+3", "@SUM(A1:A2)", "=HYPERLINK(\"http://x\",\"y\")", "\t=1+1",
            "\r=1+1", "=1", "-", "+", "@", "==", "'=already quoted", " =leading space", "=\n1"]


def csv_formula(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """A text value (a method or group name where there is one) that a spreadsheet would run as a formula."""
    if binary:
        return _fallback_binary(data, rng)
    text = rng.choice(FORMULAS) + ("" if rng.random() < 0.5 else rng.choice([" x", ",y", "|z", "$"]))
    return _replace_value(data, rng, _yaml_double_quoted(text), prefer=rng.choice([b"method", b"group"]))


# ---------------------------------------------------------------- MCAP bags

MCAP_MAGIC = b"\x89MCAP0\r\n"
_CHUNK, _MESSAGE, _DATA_END = 0x06, 0x05, 0x0F


def mcap_chunks(data: bytes) -> list[tuple[int, int, int, int]]:
    """(record start, CRC offset, records start, records length) of each uncompressed chunk of the data
    section, walking records from the magic (opcode uint8, length uint64, body); [] when that walk fails."""
    out, pos = [], len(MCAP_MAGIC)
    if not data.startswith(MCAP_MAGIC):
        return out
    while pos + 9 <= len(data):
        op, length = struct.unpack_from("<BQ", data, pos)
        body = pos + 9
        if op == _DATA_END or body + length > len(data):
            break
        if op == _CHUNK and length >= 40:
            (name_len,) = struct.unpack_from("<I", data, body + 28)
            start = body + 32 + name_len
            if data[body + 32:start] == b"" and start + 8 <= body + length:
                (size,) = struct.unpack_from("<Q", data, start)
                if start + 8 + size <= body + length:
                    out.append((pos, body + 24, start + 8, size))
        pos = body + length
    return out


def _records(data: bytes, start: int, size: int) -> list[tuple[int, int, int]]:
    """(opcode, body start, body length) of the records in ``data[start:start + size]``."""
    out, pos, end = [], start, start + size
    while pos + 9 <= end:
        op, length = struct.unpack_from("<BQ", data, pos)
        if pos + 9 + length > end:
            break
        out.append((op, pos + 9, length))
        pos += 9 + length
    return out


def crc_refreshed(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """Damage inside an MCAP chunk, then store the chunk's CRC-32 of the damaged bytes, so the change
    reaches the message decoders: flipped bits, a float32 NaN / inf / huge value, a length field
    (uint32) made 0 or huge, or a message's log time changed. Not an MCAP file: `byte_flip`."""
    chunks = mcap_chunks(data)
    if not chunks:
        return byte_flip(data, rng, binary)
    _, crc_at, start, size = rng.choice(chunks)
    messages = [(b, n) for op, b, n in _records(data, start, size) if op == _MESSAGE and n > 22]
    out = bytearray(data)
    if messages:  # half the time any message, else one picked by size (the LiDAR scans and images)
        body, length = (rng.choice(messages) if rng.random() < 0.5 else
                        rng.choices(messages, weights=[n for _, n in messages])[0])
        choice = rng.randrange(4)
        payload, plen = body + 22, length - 22  # channel id u16, sequence u32, log and publish time u64
        if choice == 0:
            for _ in range(rng.randint(1, 4)):
                out[payload + rng.randrange(plen)] ^= 1 << rng.randrange(8)
        elif choice == 1 and plen >= 8:
            at = payload + 4 + 4 * rng.randrange((plen - 4) // 4)  # CDR: 4-byte header, then aligned fields
            out[at:at + 4] = struct.pack("<f", rng.choice([float("nan"), float("inf"), -3.0e38, 1e30, 0.0]))
        elif choice == 2 and plen >= 8:
            at = payload + 4 + 4 * rng.randrange((plen - 4) // 4)
            out[at:at + 4] = struct.pack("<I", rng.choice([0, 1, 0x7FFFFFFF, 0xFFFFFFFF, 1 << 20]))
        else:
            at = body + 6
            (log,) = struct.unpack_from("<Q", out, at)
            out[at:at + 8] = struct.pack("<Q", max(0, log + rng.choice([-1, 1]) * rng.choice([1, 10**6, 10**9])))
    else:
        out[start + rng.randrange(max(size, 1))] ^= 1 << rng.randrange(8)
    out[crc_at:crc_at + 4] = struct.pack("<I", zlib.crc32(bytes(out[start:start + size])))
    return bytes(out)


def outside_chunks(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """Flip bits outside the MCAP chunks (header, message indexes, summary, footer: what no chunk CRC
    covers), or cut the file in that part. Not an MCAP file: `byte_flip`."""
    chunks = mcap_chunks(data)
    if not chunks:
        return byte_flip(data, rng, binary)
    covered = [(s, s + n) for _, _, s, n in chunks]
    free = [i for i in range(len(data)) if not any(a <= i < b for a, b in covered)]
    if rng.random() < 0.2:
        return data[:rng.choice(free)]
    out = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        out[rng.choice(free)] ^= 1 << rng.randrange(8)
    return bytes(out)


# ---------------------------------------------------------------- claimed sizes, decompression bombs

GIB = 1 << 30
#: What a reader may inflate one chunk to before refusing it (admbench's limit; the oracles in kinds.py use it).
CHUNK_LIMIT = 256 << 20
#: Names (of sequences, arrays, bags, runs) that would become paths outside their folder, or no name at all.
PATH_NAMES = ["../x", "/abs", "a/../b", "", "a\\b", "a\x01b", "..", ".", "a/", "a//b", "../../../../tmp/x",
              "a\nb", "c/../../outside"]
#: Store metadata keys whose values size something: frames of a sequence, frames per shard, array shapes.
CLAIM_KEYS = frozenset({"frames", "shard_frames", "shape", "chunk_shape"})
HUGE_CLAIMS = [10**12, 2**31, 2**32 + 7, 2**53 + 1, 2**63 - 1, 2**64, 10**30]
ODD_CLAIMS = [-1, -(2**63), 0, 2.5, "20", True, None, [1]]


def _json_doc(data: bytes) -> dict | None:
    try:
        doc = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        return None
    return doc if isinstance(doc, dict) else None


def _sites(node, keys: frozenset, want: Callable, path: tuple = ()):
    """Paths (keys and indexes) of the values under one of ``keys`` that ``want`` accepts; a list value's
    elements one by one."""
    if isinstance(node, dict):
        for key, value in node.items():
            if key in keys:
                if isinstance(value, list):
                    yield from ((*path, key, i) for i, x in enumerate(value) if want(x))
                elif want(value):
                    yield (*path, key)
            yield from _sites(value, keys, want, (*path, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from _sites(value, keys, want, (*path, i))


def _set(doc, path: tuple, value) -> None:
    for step in path[:-1]:
        doc = doc[step]
    doc[path[-1]] = value


def _is_int(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def store_claim(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """One size a store's `zarr.json` claims (a sequence's frame count, the root's frames per shard, an array's
    shape or chunk shape) made huge (10^12, past 32, 53 and 64 bits), negative, zero, off by one or of
    another type. Not JSON or no such value: `huge`."""
    doc = _json_doc(data)
    sites = list(_sites(doc, CLAIM_KEYS, _is_int)) if doc is not None else []
    if not sites:
        return huge(data, rng, binary)
    path = rng.choice(sites)
    roll = rng.random()
    if roll < 0.6:
        value = rng.choice(HUGE_CLAIMS)
    elif roll < 0.8:
        current = doc
        for step in path:
            current = current[step]
        value = current + rng.choice([-1, 1])
    else:
        value = rng.choice(ODD_CLAIMS)
    _set(doc, path, value)
    return json.dumps(doc, indent=2).encode()


def store_names(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """One name a store's `zarr.json` lists (the root's `sequences`, a sequence's `arrays`) replaced by one that
    would be a path (`../x`, `/abs`, `a/../b`), empty, or holding a backslash or a control character. Not
    JSON or no such list: `huge`."""
    doc = _json_doc(data)
    sites = list(_sites(doc, frozenset({"sequences", "arrays"}), lambda x: isinstance(x, str))) if doc else []
    if not sites:
        return huge(data, rng, binary)
    _set(doc, rng.choice(sites), rng.choice(PATH_NAMES))
    return json.dumps(doc, indent=2).encode()


def mcap_claimed_size(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """One MCAP chunk's `uncompressed_size` made huge (past the reader's limit, 32 and 64 bits) or a lie just off
    its records' length (its CRC kept). Not an MCAP file: `huge`."""
    chunks = mcap_chunks(data)
    if not chunks:
        return huge(data, rng, binary)
    pos, _, _, size = rng.choice(chunks)
    if rng.random() < 0.7:
        value = rng.choice([8 * GIB, 2**63 - 1, 2**64 - 1, 300 << 20, CHUNK_LIMIT + 1])
    else:
        value = rng.choice([0, max(size - 1, 0), size + 1, 2 * size])
    at = pos + 9 + 16   # opcode, record length; message start and end time
    return data[:at] + struct.pack("<Q", value) + data[at + 8:]


def _zstd_frame(records: bytes, claim: int | None) -> bytes:
    """``records`` as one zstd frame with no content size in its header, or one claiming ``claim`` bytes."""
    import zstandard

    comp = zstandard.ZstdCompressor(level=1, write_content_size=False).compressobj()
    frame = comp.compress(records) + comp.flush()
    if claim is None:
        return frame
    fhd = frame[4]   # frame header descriptor: no content size, not single-segment (a window descriptor follows)
    head = 6 + (0, 1, 2, 4)[fhd & 3]   # magic, descriptor, window descriptor, dictionary id
    return frame[:4] + bytes([fhd | 0xC0]) + frame[5:head] + struct.pack("<Q", claim) + frame[head:]


@functools.lru_cache(maxsize=4)
def _zeros_zstd(mib: int, sized: bool) -> bytes:
    """``mib`` MiB of zeros as one zstd frame (with its content size in the header or without), made in 1 MiB
    steps so the zeros are never held whole."""
    import zstandard

    comp = zstandard.ZstdCompressor(level=1, write_content_size=sized).compressobj(size=(mib << 20) if sized else -1)
    block = bytes(1 << 20)
    return b"".join(comp.compress(block) for _ in range(mib)) + comp.flush()


def _with_chunk(data: bytes, pos: int, body: bytes) -> bytes:
    """``data`` with the top-level MCAP record at ``pos`` replaced by a chunk of ``body``; the records after it up
    to DataEnd kept (DataEnd's CRC cleared), then a footer without a summary (whose chunk index would no longer
    fit): readers then scan the data section, chunk records included."""
    (length,) = struct.unpack_from("<Q", data, pos + 1)
    out, p = [data[:pos], struct.pack("<BQ", _CHUNK, len(body)), body], pos + 9 + length
    while p + 9 <= len(data):
        op, n = struct.unpack_from("<BQ", data, p)
        if op == _DATA_END:
            break
        out.append(data[p:p + 9 + n])
        p += 9 + n
    out += [struct.pack("<BQI", _DATA_END, 4, 0), struct.pack("<BQQQI", 0x02, 20, 0, 0, 0), MCAP_MAGIC]
    return b"".join(out)


def _zstd_chunk(data: bytes, rng: random.Random, make) -> bytes:
    """One MCAP chunk (picked by ``rng``) as ``make(records, crc)`` -> (frame, claimed size, crc) says, behind a
    zstd compression string (see `_with_chunk`)."""
    pos, crc_at, start, size = rng.choice(mcap_chunks(data))
    (crc,) = struct.unpack_from("<I", data, crc_at)
    frame, claimed, crc = make(data[start:start + size], crc)
    body = data[pos + 9:pos + 25] + struct.pack("<QII", claimed, crc, 4) + b"zstd" + struct.pack("<Q", len(frame))
    return _with_chunk(data, pos, body + frame)


def zstd_claim(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """One MCAP chunk recompressed with zstd whose header claims more than a reader may inflate: the records
    behind a frame header claiming 8 GiB (the chunk saying their true size, or 8 GiB too; the real output is
    small), or 300 MiB of zeros in a frame that says so; or, as the control, the records intact in a frame
    without a content size. The summary is dropped (see `_with_chunk`). Not an MCAP file: `truncate`."""
    if not mcap_chunks(data):
        return truncate(data, rng, binary)
    choice = rng.randrange(4)

    def make(records: bytes, crc: int):
        if choice in (0, 1):
            return _zstd_frame(records, 8 * GIB), (len(records) if choice == 0 else 8 * GIB), crc
        if choice == 2:
            return _zeros_zstd(300, True), 300 << 20, 0
        return _zstd_frame(records, None), len(records), crc
    return _zstd_chunk(data, rng, make)


def zstd_bomb(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """One MCAP chunk replaced by a real bomb: 768 MiB of zeros (24 KiB compressed) in a zstd frame without a
    content size, the chunk saying the records' size (a lie found only by inflating) or the bomb's. A reader
    must refuse it without inflating past its limit. The summary is dropped (see `_with_chunk`). Not an MCAP
    file: `truncate`."""
    if not mcap_chunks(data):
        return truncate(data, rng, binary)
    honest = rng.random() < 0.3
    return _zstd_chunk(data, rng, lambda records, crc: (_zeros_zstd(768, False),
                                                        768 << 20 if honest else len(records), 0 if honest else crc))


# ---------------------------------------------------------------- ROS1 bags

ROS1_MAGIC = b"#ROSBAG V2.0\n"


def ros1_records(data: bytes) -> list[tuple[int, dict[bytes, tuple[int, bytes]], int, int]]:
    """(record start, header fields {name: (value offset, value)}, data start, data length) of each record of a
    ROS1 bag, walking from the magic; [] when it is not one."""
    out, pos = [], len(ROS1_MAGIC)
    if not data.startswith(ROS1_MAGIC):
        return out
    while pos + 4 <= len(data):
        (hlen,) = struct.unpack_from("<I", data, pos)
        head, fields, p = pos + 4, {}, pos + 4
        if head + hlen + 4 > len(data):
            break
        while p + 4 <= head + hlen:
            (n,) = struct.unpack_from("<I", data, p)
            key, eq, value = data[p + 4:p + 4 + n].partition(b"=")
            if eq:
                fields[key] = (p + 4 + len(key) + 1, value)
            p += 4 + n
        (dlen,) = struct.unpack_from("<I", data, head + hlen)
        out.append((pos, fields, head + hlen + 4, dlen))
        pos = head + hlen + 4 + dlen
    return out


def _ros1_chunks(data: bytes):
    return [r for r in ros1_records(data) if r[1].get(b"op", (0, b""))[1] == b"\x05" and b"size" in r[1]]


def ros1_chunk_size(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """One ROS1 chunk's `size` field (its uncompressed size, uint32) made huge (past the reader's limit, up to
    4 GiB) or a lie off its data's length. Not a ROS1 bag: `huge`."""
    chunks = _ros1_chunks(data)
    if not chunks:
        return huge(data, rng, binary)
    _, fields, _, dlen = rng.choice(chunks)
    at, _ = fields[b"size"]
    if rng.random() < 0.7:
        value = rng.choice([0xFFFFFFFF, 0x80000000, 300 << 20, CHUNK_LIMIT + 1])
    else:
        value = rng.choice([0, max(dlen - 1, 0), dlen + 1, dlen // 2])
    return data[:at] + struct.pack("<I", value) + data[at + 4:]


@functools.lru_cache(maxsize=2)
def _zeros_bz2(mib: int, streams: int) -> bytes:
    """``streams`` bz2 streams of ``mib`` MiB of zeros each, one after the other (as `bz2.decompress` reads them)."""
    comp = bz2.BZ2Compressor(9)
    block = bytes(1 << 20)
    one = b"".join(comp.compress(block) for _ in range(mib)) + comp.flush()
    return one * streams


def _ros1_header(fields: list[tuple[bytes, bytes]]) -> bytes:
    body = b"".join(struct.pack("<I", len(k) + 1 + len(v)) + k + b"=" + v for k, v in fields)
    return struct.pack("<I", len(body)) + body


def ros1_bz2_bomb(data: bytes, rng: random.Random, binary: bool) -> bytes:
    """One ROS1 chunk recompressed with bz2 so that it inflates past a reader's limit: 300 MiB of zeros in one
    stream (its `size` saying the true records' size, a lie found only by inflating, or 300 MiB), 64 streams
    of 12 MiB each (768 MiB: a check that stops at the first stream's end sees 12); or, as the control, the
    records intact, bz2-compressed. The bag header's index position and every chunk-info position after the
    chunk move with it. Not a ROS1 bag: `truncate`."""
    chunks = _ros1_chunks(data)
    if not chunks:
        return truncate(data, rng, binary)
    pos, fields, start, dlen = rng.choice(chunks)
    choice = rng.randrange(4)
    if choice in (0, 1):
        payload, size = _zeros_bz2(300, 1), (dlen if choice == 0 else 300 << 20)
    elif choice == 2:
        payload, size = _zeros_bz2(12, 64), dlen
    else:
        payload, size = bz2.compress(data[start:start + dlen]), dlen
    record = _ros1_header([(b"op", b"\x05"), (b"compression", b"bz2"), (b"size", struct.pack("<I", size))]) + \
        struct.pack("<I", len(payload)) + payload
    end = start + dlen
    delta = len(record) - (end - pos)
    out = bytearray(data[:pos] + record + data[end:])

    def moved(offset: int) -> None:   # a uint64 file position at ``offset``, past the chunk: shifted
        (value,) = struct.unpack_from("<Q", out, offset)
        if value > pos:
            struct.pack_into("<Q", out, offset, value + delta)

    for _rpos, rfields, _, _ in ros1_records(bytes(out)):
        op = rfields.get(b"op", (0, b""))[1]
        if op == b"\x03" and b"index_pos" in rfields:
            moved(rfields[b"index_pos"][0])
        elif op == b"\x06" and b"chunk_pos" in rfields:
            moved(rfields[b"chunk_pos"][0])
    return bytes(out)


#: Mutations that apply to every file kind.
GENERIC: dict[str, Mutation] = {
    "truncate": truncate, "byte_flip": byte_flip, "field_count": field_count, "nan_inf": nan_inf, "huge": huge,
    "empty": empty, "encoding": encoding, "duplicate_line": duplicate_line, "reorder_lines": reorder_lines,
}
#: Mutations of YAML documents (results specs).
YAML: dict[str, Mutation] = {"alias_bomb": alias_bomb, "deep_nesting": deep_nesting, "yaml_tag": yaml_tag,
                             "markup_text": markup_text, "csv_formula": csv_formula}
#: Mutations of MCAP files.
MCAP: dict[str, Mutation] = {"crc_refreshed": crc_refreshed, "outside_chunks": outside_chunks,
                             "mcap_claimed_size": mcap_claimed_size, "zstd_claim": zstd_claim, "zstd_bomb": zstd_bomb}
#: Mutations of ROS1 bags.
ROS1: dict[str, Mutation] = {"ros1_chunk_size": ros1_chunk_size, "ros1_bz2_bomb": ros1_bz2_bomb}
#: Mutations of a store's metadata (`zarr.json`).
STORE: dict[str, Mutation] = {"store_claim": store_claim, "store_names": store_names}
MUTATIONS: dict[str, Mutation] = {**GENERIC, **YAML, **MCAP, **ROS1, **STORE}
