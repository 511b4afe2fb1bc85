"""Reader for the CARLA-Loc raw layout (``<root>/<Town>/common_data.pkl`` + per-frame pickles and images).

Layout and its unknowns: ``shared/datasets/carla_loc_format.md`` and ``data_cards/carla_loc.md``. Keys that
no public code documents (ground truth, radar) are configurable (`keys.CarlaLocKeys`, defaults = what
``admbench synth carla-loc`` writes); a missing key is reported with the keys that exist and the CLI
option that maps them. Everything is converted to admbench conventions on read (`conventions`):
right-handed frames, IMU warm-up samples 0-1 dropped, rates measured from the timestamps, streams
matched on the common simulation clock, ground-truth poses rebased so the first frame is the identity.

One room per job: `keys` (where each stream lives), `common_data` (a town's shared streams, validated and
converted), `discovery` (towns, sequences, their folders), `frame_files` (per-frame files), `streams`
(pairing streams to the LiDAR sweeps), `sensor_config` (extrinsics, camera size), `splits`, `geometry`
(the LiDAR's range-image geometry), `sequence` (one sequence's frames) and `reader` (`open_carla_loc`,
the entry point).
"""

from admbench.preprocess.readers.carla_loc.common_data import TownData, load_town
from admbench.preprocess.readers.carla_loc.frame_files import sorted_frame_files
from admbench.preprocess.readers.carla_loc.geometry import estimate_lidar_geometry, lidar_projection_params
from admbench.preprocess.readers.carla_loc.keys import CarlaLocKeys, describe_keys
from admbench.preprocess.readers.carla_loc.options import READER, TEST_TOWNS, TOWNS
from admbench.preprocess.readers.carla_loc.reader import open_carla_loc
from admbench.preprocess.readers.carla_loc.sequence import CarlaLocSequence
from admbench.preprocess.readers.carla_loc.splits import check_split_leakage, split_of

__all__ = ["CarlaLocKeys", "CarlaLocSequence", "READER", "TEST_TOWNS", "TOWNS", "TownData", "check_split_leakage",
           "describe_keys", "estimate_lidar_geometry", "lidar_projection_params", "load_town", "open_carla_loc",
           "sorted_frame_files", "split_of"]
