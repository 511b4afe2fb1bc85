"""Content hashes of a store: per array and block (shard), per block, per sequence.

The writer journals the hash of every array's block when it is written; the reader checks a
block against it the first time it reads it, and `inspect --check` recomputes them all. Hashes
cover the decoded values (dtype, shape and bytes), so they do not depend on the compressor.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Mapping

import numpy as np


def array_hash(values: np.ndarray) -> str:
    """sha256 of one array block: dtype, shape, then the C-order bytes."""
    values = np.ascontiguousarray(values)
    digest = hashlib.sha256(f"{values.dtype.str}{values.shape}".encode())
    digest.update(memoryview(values).cast("B"))
    return digest.hexdigest()


def block_hash(array_hashes: Mapping[str, str]) -> str:
    """Hash of one block of every array, from the per-array hashes (in name order)."""
    return hashlib.sha256("".join(f"{name}:{array_hashes[name]};"
                                  for name in sorted(array_hashes)).encode()).hexdigest()


def sequence_hash(block_hashes: Iterable[str]) -> str:
    """Content hash of a sequence: sha256 over its block hashes in frame order."""
    return hashlib.sha256("".join(block_hashes).encode()).hexdigest()
