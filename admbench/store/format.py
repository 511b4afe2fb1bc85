"""Layout constants of the store shared by writer, reader and checker.

Bump `FORMAT_VERSION` on any change that an older reader would misread.
"""

from __future__ import annotations

from dataclasses import dataclass

import zarr

from admbench import defaults as LIBRARY_DEFAULTS
from admbench.errors import AdmbenchError

#: Root attribute holding the integer format version.
FORMAT_KEY = "admbench_format"
#: Version written by this admbench; readers refuse every other version. 3: the root's `metadata_hash` covers the
#: statistics, splits, calibration and parameters (format 2 had no hash over them).
FORMAT_VERSION = 3
#: Progress journal kept in the store directory while it is being written (deleted on completion).
PROGRESS_FILE = "admbench_progress.json"
#: Default frames per shard (and per write block): one shard is one file per array.
DEFAULT_SHARD_FRAMES = LIBRARY_DEFAULTS.SHARD_FRAMES


class StoreError(AdmbenchError):
    """A store that cannot be used: not an admbench store, another format version, incomplete."""


@dataclass(frozen=True)
class ArraySpec:
    """One per-frame array of a sequence group: name, shape of one frame, dtype.

    ``image=True`` arrays get one-frame chunks grouped into shards of `shard_frames` frames, so a
    training window reads T+1 small chunks while the file count stays at one file per shard;
    small per-frame arrays (pose, time, imu) get one chunk per shard-sized block of frames.
    """

    name: str
    frame_shape: tuple[int, ...]
    dtype: str
    image: bool = False

    def chunking(self, shard_frames: int) -> tuple[tuple[int, ...], tuple[int, ...] | None]:
        """(chunks, shards) for this array."""
        if self.image:
            return (1, *self.frame_shape), (shard_frames, *self.frame_shape)
        return (shard_frames, *self.frame_shape), None


def compressor() -> zarr.codecs.BloscCodec:
    """Blosc-zstd with bit-shuffle (DESIGN §4), level 1: as small as level 3 on LiDAR images, 2.5x faster."""
    return zarr.codecs.BloscCodec(cname="zstd", clevel=1, shuffle="bitshuffle")
