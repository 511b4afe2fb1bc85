"""Seeded mutations of an input file's bytes: each is ``(data, rng, binary) -> bytes``.

Text mutations work on lines and numeric tokens; for binary files (scans, PNGs, pickles,
checkpoints) the same idea is applied to bytes or aligned float32 values, so every mutation
name applies to every file kind.
"""

from __future__ import annotations

import random
import re
import struct
from typing import Callable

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


MUTATIONS: dict[str, Mutation] = {
    "truncate": truncate, "byte_flip": byte_flip, "field_count": field_count, "nan_inf": nan_inf, "huge": huge,
    "empty": empty, "encoding": encoding, "duplicate_line": duplicate_line, "reorder_lines": reorder_lines,
}
