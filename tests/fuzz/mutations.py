"""Seeded mutations of an input file's bytes: each is ``(data, rng, binary) -> bytes``.

`GENERIC` mutations work on lines and numeric tokens; for binary files (scans, PNGs, pickles,
checkpoints, bags) the same idea is applied to bytes or aligned float32 values, so each of them
applies to every file kind. The others aim at one format and are listed by the kinds that read it
(`FileKind.mutations`): YAML anchors and aliases that expand hugely, deep nesting, tags, text
holding Markdown / LaTeX specials and spreadsheet formulas (results specs), and MCAP bags damaged
behind a refreshed chunk CRC or outside the chunks. Every mutation is deterministic given its rng.
"""

from __future__ import annotations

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


#: Mutations that apply to every file kind.
GENERIC: dict[str, Mutation] = {
    "truncate": truncate, "byte_flip": byte_flip, "field_count": field_count, "nan_inf": nan_inf, "huge": huge,
    "empty": empty, "encoding": encoding, "duplicate_line": duplicate_line, "reorder_lines": reorder_lines,
}
#: Mutations of YAML documents (results specs).
YAML: dict[str, Mutation] = {"alias_bomb": alias_bomb, "deep_nesting": deep_nesting, "yaml_tag": yaml_tag,
                             "markup_text": markup_text, "csv_formula": csv_formula}
#: Mutations of MCAP files.
MCAP: dict[str, Mutation] = {"crc_refreshed": crc_refreshed, "outside_chunks": outside_chunks}
MUTATIONS: dict[str, Mutation] = {**GENERIC, **YAML, **MCAP}
