"""The named sensor configurations, in one place: what a model trains on (`model.sensors=LVIO`) and what a
table row's `config` may be. Ground floor: the model and the tables both read it."""

from __future__ import annotations

#: Every sensor a store, a model or a benchmark condition names: the one list, in stream order (the frame
#: streams LiDAR and camera, the IMU, then radar, the order the readers build and report them). A named set
#: below lists its sensors in the model's own order instead (RLVIO puts radar first, as the paper names it):
#: that order is the model's input order, recorded in configs and checkpoints.
SENSORS = ("lidar", "rgb", "imu", "radar")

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
