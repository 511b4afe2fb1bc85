"""The synthetic sensors' default settings, written once for the generators and the `admbench synth` options.

Light on purpose (no numpy, no ray casting): the CLI reads these to declare its options' defaults.
"""

from __future__ import annotations

#: KITTI layout: the HDL-64E and the KITTI odometry camera / clock.
KITTI_LIDAR_BEAMS = 64
HDL64E_COLUMNS = 2083
"""Firings per laser per revolution of an HDL-64E at 10 Hz (0.1728 deg azimuth step)."""
KITTI_FRAME_PERIOD = 0.1036
"""s between KITTI odometry frames (times.txt spacing)."""
KITTI_RAW_DATE = "2011_10_03"

#: CARLA-Loc layout: CARLA's ray-cast LiDAR blueprint (HDL-64E-like FOV) and its default RGB camera.
CARLA_LIDAR_CHANNELS = 64
CARLA_LIDAR_UPPER_FOV = 2.0
CARLA_LIDAR_LOWER_FOV = -24.8
CARLA_LIDAR_POINTS_PER_SECOND = 1_310_720   # 2048 points per channel per sweep at 10 Hz
CARLA_CAMERA_SIZE = (800, 600)
CARLA_CAMERA_FOV = 90.0

#: Both: moving traffic and sun shadows.
MOVING_PER_KM = 25.0
SHADOWS = True
