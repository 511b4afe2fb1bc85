"""Preprocessing parameters per stream (`lidar`, `rgb`, `radar`, `imu`) and of the store layout.

Each is recorded in the store (`params.<stream>`), each field is a command-line option of
`admbench preprocess` (`admbench.config.options`), and the transforms fill what a caller leaves out from
here: one declaration per parameter.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from admbench.config.checks import check_choices
from admbench.config.fields import setting
from admbench.errors import ConfigError
from admbench.sensor_sets import SENSORS

#: CARLA-Loc's recorded weathers and dynamics (folder names below each town).
WEATHERS = ("ClearNoon", "FoggyNoon", "RainyNight")
DYNAMICS = ("static", "dynamic")
RADAR_DENSITIES = ("log1p", "count")
KITTI_IMU_SOURCES = ("extract", "sync")


@dataclass(frozen=True)
class LidarParams:
    """Spherical projection of a scan (KITTI HDL-64E, DESIGN §3) and the normal-image depth-jump limit."""

    height: int = setting(64, "Spherical image rows (HDL-64E: 64).")
    width: int = setting(1024, "Spherical image columns.")
    fov_up_deg: float = setting(3.0, "Upper vertical field of view, degrees.")
    fov_down_deg: float = setting(-25.0, "Lower vertical field of view, degrees.")
    min_range: float = setting(0.5, "Drop points closer than this (m).")
    max_range: float = setting(120.0, "Drop points farther than this (m).")
    max_depth_jump: float = setting(0.2, "Max relative range jump between normal neighbours.")

    def check(self) -> None:
        """A ConfigError for a projection that cannot work."""
        if self.height < 2 or self.width < 2:
            raise ConfigError(f"lidar image size must be at least 2x2, got {self.height}x{self.width}")
        if self.fov_up_deg <= self.fov_down_deg:
            raise ConfigError(f"lidar fov_up ({self.fov_up_deg}°) must exceed fov_down ({self.fov_down_deg}°)")
        if not 0 <= self.min_range < self.max_range:
            raise ConfigError(f"lidar ranges need 0 <= min_range < max_range, got {self.min_range}, "
                              f"{self.max_range}")


@dataclass(frozen=True)
class RgbParams:
    """Stored camera size: KITTI's 1241x376 halved, rounded to multiples of 32 (CNN-friendly)."""

    height: int = setting(192, "Stored image height (pixels).")
    width: int = setting(640, "Stored image width (pixels).")

    def check(self) -> None:
        if self.height < 1 or self.width < 1:
            raise ConfigError(f"rgb size must be positive, got {self.height}x{self.width}")


@dataclass(frozen=True)
class RadarGrid:
    """Extent (m) and cell size (m) of the radar bird's-eye grid; recorded in the store.

    The defaults fit CARLA's default radar (30°×30° field of view, 100 m range): x 0..100 m forward,
    y −32..32 m (100 m·tan 15° = 26.8 m plus margin), 1 m cells -> a (3, 100, 64) grid."""

    x_min: float = setting(0.0, "Radar BEV grid start ahead of the radar (m).")
    x_max: float = setting(100.0, "Radar BEV grid end ahead (m).")
    y_min: float = setting(-32.0, "Radar BEV grid right edge (m, y left).")
    y_max: float = setting(32.0, "Radar BEV grid left edge (m).")
    resolution: float = setting(1.0, "Radar BEV cell size (m).")
    density: str = setting("log1p", "Density channel: log1p or count.", choices=RADAR_DENSITIES)

    def __post_init__(self) -> None:
        if not (self.x_max > self.x_min and self.y_max > self.y_min and self.resolution > 0):
            raise ConfigError(f"empty radar BEV grid: {self}")
        if self.density not in RADAR_DENSITIES:
            raise ConfigError(f"radar BEV density must be 'log1p' or 'count', not {self.density!r}")
        check_choices(self, "radar")

    @property
    def shape(self) -> tuple[int, int]:
        """(Hb, Wb): rows along x, columns along y."""
        return (int(round((self.x_max - self.x_min) / self.resolution)),
                int(round((self.y_max - self.y_min) / self.resolution)))

    def as_attrs(self) -> dict[str, Any]:
        return {**asdict(self), "shape": list(self.shape),
                "channels": ["density", "mean_height_m", "mean_doppler_mps"],
                "axes": "row = x forward from x_min, column = y left from y_min"}


@dataclass(frozen=True)
class ImuParams:
    """Resampling of the raw IMU stream into each frame's window."""

    max_gap: float = setting(3.0, "Largest IMU gap inside a valid window, in sample periods.")
    kitti_source: str = setting("extract", "extract (100 Hz) or sync (10 Hz fallback, recorded).",
                                choices=KITTI_IMU_SOURCES)


@dataclass(frozen=True)
class StoreParams:
    """Layout of the store's files."""

    shard_frames: int = setting(64, "Frames per shard file (and per resumable write block).", low=1)


@dataclass(frozen=True)
class KittiReader:
    """Options of the KITTI odometry reader (`admbench preprocess kitti`)."""

    sensors: tuple[str, ...] = setting(("lidar", "rgb", "imu"), "Streams to build: lidar, rgb, imu.")


@dataclass(frozen=True)
class CarlaLocReader:
    """Options of the CARLA-Loc reader (`admbench preprocess carla-loc`)."""

    sensors: tuple[str, ...] = setting(SENSORS, f"Streams to build: {', '.join(SENSORS)}.")
    test_towns: tuple[str, ...] = setting(("Town05",), "Towns of the test split; every other town is train.")
    input_handedness: str = setting("left", "left: raw CARLA, converted; right: already converted.",
                                    choices=("left", "right"))
    handedness_check: str = setting("error", "Gyro vs ground-truth yaw-rate sign: error, warn, off.",
                                    choices=("error", "warn", "off"))
    imu_warmup: int = setting(2, "Leading IMU samples dropped (CARLA warm-up artefacts).", low=0)
    count_mismatch: str = setting("error", "Files vs timestamps count differ: error or trim.",
                                  choices=("error", "trim"))


@dataclass(frozen=True)
class RosbagReader:
    """Options of the ROS bag reader (`admbench preprocess rosbag`)."""

    lidar_topic: str = setting("/velodyne", "sensor_msgs/PointCloud2 topic (the frame clock).")
