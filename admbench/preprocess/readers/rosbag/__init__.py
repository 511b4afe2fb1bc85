"""Reader for ROS bags (ROS1 `.bag`, ROS2 sqlite3 / mcap folders) through `rosbags`: `open_rosbag`.

One bag is one sequence (named after the bag). Frames are the LiDAR messages (sensor_msgs/PointCloud2,
header stamps must increase); IMU samples (sensor_msgs/Imu) are cut into the same 16-sample windows as
for the other readers, images (sensor_msgs/Image, mono8 / rgb8 / bgr8) and ground truth are matched to
each sweep by stamp. Ground truth comes from a topic (nav_msgs/Odometry, geometry_msgs/PoseStamped or
PoseWithCovarianceStamped) or a TUM / KITTI file; extrinsics from a YAML file (``T_body_lidar``,
``T_body_imu``, ``T_body_camera``: 4x4). Messages are read lazily, frame by frame, by their log time.

One room per job: `messages` (decoding each message type), `bag_file` (opening a bag, reading it, naming
damage), `extrinsics` (the extrinsics file), `sequence` (one bag's frames) and `reader` (`open_rosbag`,
the entry point).
"""

from admbench.preprocess.readers.rosbag.extrinsics import read_extrinsics
from admbench.preprocess.readers.rosbag.messages import (
                                                 ABSURD_NEAR,
                                                 ABSURD_RANGE,
                                                 GT_TYPES,
                                                 IMAGE,
                                                 IMU,
                                                 POINTCLOUD,
                                                 image_to_rgb,
                                                 pointcloud_to_points,
)
from admbench.preprocess.readers.rosbag.reader import IMU_DEFAULTS, open_rosbag
from admbench.preprocess.readers.rosbag.sequence import BagSequence

__all__ = ["ABSURD_NEAR", "ABSURD_RANGE", "BagSequence", "GT_TYPES", "IMAGE", "IMU", "IMU_DEFAULTS", "POINTCLOUD",
           "image_to_rgb", "open_rosbag", "pointcloud_to_points", "read_extrinsics"]
