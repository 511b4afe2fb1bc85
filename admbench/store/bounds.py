"""Limits on what a store's metadata may claim, checked before anything is sized by it.

A store's `zarr.json` files are text anyone can edit: a frame count of 10^12 would make the shard scan of
opening loop for hours, a sequence name `../../x` would become a path outside the store, a frame of 10^9
pixels would be allocated on the first read. Every such value is checked here when the store is opened,
and a value outside its limit is a `StoreError` naming the store, the sequence and the claim.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from admbench.output_paths import name_problem
from admbench.store.format import StoreError

#: Frames of one sequence: KITTI's longest drive has 4,661, a CARLA-Loc run a few thousand.
MAX_FRAMES = 10_000_000
#: Bytes of one frame of one array (a 64x2048 float32 vertex+normal image is 3 MiB).
MAX_FRAME_BYTES = 256 * 2**20
#: Sequences of one store.
MAX_SEQUENCES = 100_000
#: Frames per shard: the writer uses 64.
MAX_SHARD_FRAMES = 100_000
def check_sequence_list(path: Path, listed: Any) -> list[str]:
    """The root's `sequences` list, each name checked, or a StoreError."""
    if not isinstance(listed, list):
        raise StoreError(f"{path}: the root attribute 'sequences' is {type(listed).__name__}, not a list")
    if len(listed) > MAX_SEQUENCES:
        raise StoreError(f"{path}: the root attribute 'sequences' lists {len(listed)} sequences, more than the "
                         f"limit {MAX_SEQUENCES}; the store's metadata is damaged")
    for name in listed:
        why = name_problem(name)
        if why:
            raise StoreError(f"{path}: the root attribute 'sequences' holds {why}; the store's metadata is damaged")
    return listed


def check_shard_frames(path: Path, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_SHARD_FRAMES:
        raise StoreError(f"{path}: shard_frames {value!r} is not an integer in 1..{MAX_SHARD_FRAMES}; the store's "
                         "metadata is damaged")
    return value


def check_frames(path: Path, sequence: str, value: Any) -> int:
    """A sequence's `frames` attribute, an integer in 0..MAX_FRAMES."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_FRAMES:
        raise StoreError(f"{path}: sequence {sequence}: frame count {value!r} is not an integer in 0..{MAX_FRAMES}; "
                         "the store's metadata is damaged")
    return value


def check_array_frames(path: Path | None, sequence: str, name: str, shape: tuple[int, ...], frames: int) -> None:
    """An array's first axis is the sequence's frame count (before its shard files are looked for)."""
    if not shape or shape[0] != frames:
        raise StoreError(f"{path}: sequence {sequence}, array {name}: shape {tuple(shape)} does not hold the "
                         f"sequence's {frames} frames along its first axis; the store's metadata is damaged")


def check_frame_bytes(path: Path, sequence: str, name: str, shape: tuple[int, ...], itemsize: int) -> None:
    """One frame of an array is at most MAX_FRAME_BYTES, its frame axis at most MAX_FRAMES long."""
    if not shape or not 0 <= int(shape[0]) <= MAX_FRAMES:
        raise StoreError(f"{path}: sequence {sequence}, array {name}: shape {tuple(shape)} claims more than "
                         f"{MAX_FRAMES} frames; the store's metadata is damaged")
    frame_bytes = math.prod(int(s) for s in shape[1:]) * int(itemsize)
    if frame_bytes > MAX_FRAME_BYTES:
        raise StoreError(f"{path}: sequence {sequence}, array {name}: one frame of shape {tuple(shape[1:])} is "
                         f"{frame_bytes} bytes, more than the limit {MAX_FRAME_BYTES}; the store's metadata is damaged")
