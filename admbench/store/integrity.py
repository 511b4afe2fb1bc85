"""Damage checks shared by the reader and `inspect --check`: missing arrays and shard files,
blocks that cannot be decoded, blocks whose content differs from the hash journalled at write time.

A missing shard file would read as zeros (zarr's fill value) and a corrupt one as a Blosc or
checksum traceback; both become one message naming sequence, array and shard instead.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import zarr

from admbench.store.hashing import array_hash


def shard_path(store: Path, sequence: str, arr: zarr.Array, index: int) -> Path:
    """File of the `index`-th shard (or chunk, for unsharded arrays) along the frame axis."""
    key = arr.metadata.encode_chunk_key((index,) + (0,) * (arr.ndim - 1))
    return Path(store) / sequence / arr.basename / key


def block_range(index: int, shard_frames: int, n: int) -> tuple[int, int]:
    return index * shard_frames, min((index + 1) * shard_frames, n)


def where(sequence: str, name: str, index: int, shard_frames: int, n: int) -> str:
    a, b = block_range(index, shard_frames, n)
    return f"sequence {sequence}, array {name}, shard {index} (frames {a}-{b - 1})"


def missing_arrays(listed: list[str], present: dict[str, zarr.Array]) -> list[str]:
    return [name for name in listed if name not in present]


def missing_shards(store: Path, sequence: str, arr: zarr.Array, n: int, shard_frames: int) -> list[int]:
    """Shard indices whose file is absent (every block is written with all its files)."""
    count = -(-n // shard_frames)
    return [i for i in range(count) if not shard_path(store, sequence, arr, i).is_file()]


def permission_problem(exc: BaseException) -> str | None:
    """The words for a read that failed because a file may not be read (not damage), else None."""
    seen = exc
    while seen is not None:
        if isinstance(seen, PermissionError):
            where = f" ({seen.filename})" if seen.filename else ""
            return (f"cannot be read: permission denied{where}; the data is not known to be damaged, make the "
                    "store's files readable (chmod / chown) rather than rebuilding it")
        seen = seen.__cause__ or seen.__context__
    return None


def read_block(arr: zarr.Array, index: int, shard_frames: int, n: int) -> np.ndarray:
    """Decode one block; any decoding failure is raised as ValueError with a short reason."""
    a, b = block_range(index, shard_frames, n)
    try:
        return arr[a:b]
    except Exception as exc:  # noqa: BLE001 - codec/checksum/index errors all mean: damaged bytes
        denied = permission_problem(exc)
        if denied:
            raise PermissionError(denied) from None
        reason = f"{type(exc).__name__}: {exc}".splitlines()[0][:160]
        raise ValueError(f"cannot be decoded, corrupt compressed chunk or shard index ({reason})") from None


def hash_problem(values: np.ndarray, expected: str | None) -> str | None:
    """Why `values` do not match the journalled hash, or None when they do."""
    if expected is None:
        return "has no recorded content hash"
    got = array_hash(values)
    if got != expected:
        return f"content {got[:12]}… differs from the hash recorded when it was written ({expected[:12]}…)"
    return None
