"""Library defaults that the command line shows as its own (kept free of heavy imports so `--help` stays fast).

The transforms (`preprocess.lidar`, `preprocess.camera`, `preprocess.normals`) and the store writer read their
defaults from here, and the CLI options use the same values: one place to change a default.
"""

#: Spherical projection of the LiDAR (KITTI HDL-64E, DESIGN §3) and the normal-image depth-jump limit.
LIDAR = {"height": 64, "width": 1024, "fov_up_deg": 3.0, "fov_down_deg": -25.0, "min_range": 0.5,
         "max_range": 120.0, "max_depth_jump": 0.2}
#: Stored camera size: KITTI's 1241x376 halved, rounded to multiples of 32 (CNN-friendly).
RGB = {"height": 192, "width": 640}
#: Frames per store shard (and per resumable write block).
SHARD_FRAMES = 64
