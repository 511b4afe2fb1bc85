"""The preprocessing defaults as plain mappings, for code that reads them as such (`admbench.store.format`,
the transforms, benchmarks). They are made from the typed sections of `admbench.config.preprocess`, where
each default is declared once.
"""

from admbench.config.fields import default_of, section_defaults
from admbench.config.preprocess import LidarParams, RgbParams, StoreParams

#: Spherical projection of the LiDAR (KITTI HDL-64E, DESIGN §3) and the normal-image depth-jump limit.
LIDAR = section_defaults(LidarParams)
#: Stored camera size: KITTI's 1241x376 halved, rounded to multiples of 32 (CNN-friendly).
RGB = section_defaults(RgbParams)
#: Frames per store shard (and per resumable write block).
SHARD_FRAMES = default_of(StoreParams, "shard_frames")
