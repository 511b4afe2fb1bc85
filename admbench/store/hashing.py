"""Content hashes of a store: per array and block (shard), per block, per sequence, and of its metadata.

The writer journals the hash of every array's block when it is written; the reader checks a
block against it the first time it reads it, and `inspect --check` recomputes them all. Hashes
cover the decoded values (dtype, shape and bytes), so they do not depend on the compressor. The metadata hash
covers every attribute a result depends on and no array hash sees — the normalisation statistics, each
sequence's split and calibration, the preprocessing parameters — so that an edited `zarr.json` is found.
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


#: Attributes the metadata hash leaves out: itself, and the per-block hashes (the content hash covers them).
UNHASHED = ("metadata_hash", "block_hashes")


def metadata_hash(root_attrs: Mapping, sequence_attrs: Mapping[str, Mapping]) -> str:
    """sha256 of the root's and every sequence's attributes (all but `UNHASHED`) in canonical JSON."""
    from admbench.digests import canonical_json_sha256

    def kept(attrs: Mapping) -> dict:
        return {k: v for k, v in attrs.items() if k not in UNHASHED}

    return canonical_json_sha256({"root": kept(root_attrs),
                                  "sequences": {name: kept(a) for name, a in sorted(sequence_attrs.items())}})
