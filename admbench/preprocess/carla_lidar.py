"""Old home of the CARLA LiDAR geometry estimate, now `admbench.preprocess.carla_loc.geometry`; kept for importers."""

from admbench.preprocess.carla_loc.geometry import estimate_lidar_geometry

__all__ = ["estimate_lidar_geometry"]
