"""The named sensor configurations, in one place: what a model trains on (`model.sensors=LVIO`) and what a
table row's `config` may be. Ground floor: the model and the tables both read it."""

from __future__ import annotations

SENSORS = ("radar", "lidar", "rgb", "imu")

#: sensor -> its name in tables and reports.
SENSOR_NAMES: dict[str, str] = {"lidar": "LiDAR", "rgb": "camera", "imu": "IMU", "radar": "radar"}

#: name -> sensors, in the model's order (the paper's LIO / VIO / LVIO / RLVIO; LO and VO, one sensor alone).
SENSOR_SETS: dict[str, list[str]] = {
    "LO": ["lidar"],
    "VO": ["rgb"],
    "LIO": ["lidar", "imu"],
    "VIO": ["rgb", "imu"],
    "LVIO": ["lidar", "rgb", "imu"],
    "RLVIO": ["radar", "lidar", "rgb", "imu"],
}

#: name -> the group a table prints its rows under.
LABELS: dict[str, str] = {
    "LO": "LiDAR only",
    "VO": "Vision only",
    "LIO": "LiDAR–IMU",
    "VIO": "Vision–IMU",
    "LVIO": "LiDAR–Vision–IMU",
    "RLVIO": "Radar–LiDAR–Vision–IMU",
}
