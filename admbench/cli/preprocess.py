"""`admbench preprocess <format>`: raw dataset -> Zarr store.

Each format is one command function; the options every format shares (output, workers,
resume, LiDAR image, RGB size, shard size) are the module-level `Option` objects below and
`run_store`, so adding a format is one small function in `register`. Every option that sets a
preprocessing parameter is made from its typed field (`admbench.config.preprocess`), which holds its
default and help.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

import typer

from admbench.cli.vocabulary import (
    comma_list,
    progress_alias,
    quiet_option,
    seq_alias,
    sequence_alias,
    sequences_option,
    show_progress,
    wanted_sequences,
)
from admbench.config.options import section_option
from admbench.config.preprocess import (
    DYNAMICS,
    WEATHERS,
    CarlaLocReader,
    ImuParams,
    KittiReader,
    LidarParams,
    RadarGrid,
    RgbParams,
    RosbagReader,
    StoreParams,
)

OUT = typer.Option(..., "--out", "-o", help="Output Zarr store directory.")
WORKERS = typer.Option(2, "--workers", "-j", min=1,
                       help="Worker processes (local engine; Dask: size of the local cluster started). Both engines "
                       "start at most one per usable CPU core and per block to write; a larger number is reduced "
                       "to that, with a notice.")
ENGINE = typer.Option("local", "--engine", help="local: processes on this machine; dask: a Dask cluster "
                      "(--dask-address, else a LocalCluster of --workers processes).")
DASK_ADDRESS = typer.Option(None, "--dask-address", help="Scheduler of a running Dask cluster, tcp://HOST:PORT "
                            "(workers need the raw data and --out on a shared filesystem).")
RESUME = typer.Option(True, "--resume/--no-resume", help="Resume an interrupted store written with the same options.")
OVERWRITE = typer.Option(False, "--overwrite", help="Delete an existing admbench store at --out first (complete or "
                         "interrupted). Any other folder, one holding an input, or a symbolic link is refused.")
SKIP_BAD = typer.Option(False, "--skip-bad-frames",
                        help="Mark frames with bad input invalid (reported) instead of stopping.")
SHARD = section_option(StoreParams, "shard_frames", "--shard-frames", min=1)
QUIET = quiet_option("No progress bar (by default one with frames/s and ETA, on stderr).")
PROGRESS = progress_alias()
LIDAR_H = section_option(LidarParams, "height", "--lidar-height")
LIDAR_W = section_option(LidarParams, "width", "--lidar-width")
FOV_UP = section_option(LidarParams, "fov_up_deg", "--fov-up")
FOV_DOWN = section_option(LidarParams, "fov_down_deg", "--fov-down")
MIN_RANGE = section_option(LidarParams, "min_range", "--min-range")
MAX_RANGE = section_option(LidarParams, "max_range", "--max-range")
DEPTH_JUMP = section_option(LidarParams, "max_depth_jump", "--normal-depth-jump")
RGB_H = section_option(RgbParams, "height", "--rgb-height")
RGB_W = section_option(RgbParams, "width", "--rgb-width")
IMU_MAX_GAP = section_option(ImuParams, "max_gap", "--imu-max-gap")


def lidar_params(height: int, width: int, fov_up: float, fov_down: float, min_range: float, max_range: float,
                 depth_jump: float) -> dict[str, Any]:
    """The `lidar` transform parameters from the shared options, typed and checked once (`LidarParams`)."""
    params = LidarParams(height=height, width=width, fov_up_deg=fov_up, fov_down_deg=fov_down, min_range=min_range,
                         max_range=max_range, max_depth_jump=depth_jump)
    params.check()
    return asdict(params)


def rgb_params(height: int, width: int) -> dict[str, Any]:
    """The `rgb` transform parameters from the shared options (`RgbParams`)."""
    return asdict(RgbParams(height=height, width=width))


def check_engine(engine: str, dask_address: str | None) -> None:
    """Refuse engine options that cannot work, before any data is read."""
    from admbench.preprocess.engine import check_engine as check

    check(engine, dask_address)


def check_out(out: Path, overwrite: bool, inputs: list[Path | None]) -> None:
    """Refuse an unusable --out (not a store, an input, a link) before any input is read."""
    from admbench.store.writer import check_output

    check_output(out, overwrite=overwrite, inputs=inputs)


def run_store(spec, out: Path, params: dict[str, Any], *, workers: int, resume: bool, overwrite: bool,
              skip_bad: bool, shard_frames: int, progress: bool, engine: str = "local",
              dask_address: str | None = None, inputs: list[Path | None] = ()) -> None:
    """Run the shared pipeline and print the summary; ``inputs``: every path given on the command line."""
    from admbench.disk_full import reporting_disk_full
    from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess

    check_engine(engine, dask_address)
    for w in spec.warnings:
        typer.echo(f"warning: {w}", err=True)
    params = {**params, "store": asdict(StoreParams(shard_frames=shard_frames))}
    from admbench.store.writer import CompleteStore

    try:
        with reporting_disk_full(out, "the store", "it stays incomplete (refused by readers) and resumable: free "
                                 "space and re-run the same command"):
            summary = run_preprocess(params, PreprocessRequest(
                spec, out, workers=workers, resume=resume, overwrite=overwrite, progress=progress,
                on_error="mark" if skip_bad else "raise", engine=engine, dask_address=dask_address,
                echo=lambda line: typer.echo(line, err=True), inputs=list(inputs)))
    except CompleteStore as done:   # the same command again: as the demo does, a finished step is reused
        typer.echo(str(done))
        return
    typer.echo(summary.format())


def kitti(
    odometry_root: Path = typer.Argument(..., help="KITTI odometry 'dataset' folder (sequences/, poses/)."),
    out: Path = OUT,
    raw: Path | None = typer.Option(None, "--raw", help="KITTI raw root (DATE/DATE_drive_NNNN_{sync,extract}, NNNN "
                                     "the drive number)."),
    sequences: list[str] | None = sequences_option("Comma list, e.g. 00,05 (default: all with poses)."),
    seq: list[str] | None = seq_alias(),
    sequence: list[str] | None = sequence_alias(),
    sensors: str = section_option(KittiReader, "sensors", "--sensors"),
    mapping: Path | None = typer.Option(None, "--mapping", help="Odometry->raw table (devkit format); default: "
                                           "mapping.txt beside the odometry root, else the devkit table."),
    imu_source: str = section_option(ImuParams, "kitti_source", "--imu-source"),
    allow_missing_imu: bool = typer.Option(False, "--allow-missing-imu",
                                           help="Store all-invalid IMU windows for sequences without raw data."),
    imu_max_gap: float = IMU_MAX_GAP,
    workers: int = WORKERS, engine: str = ENGINE, dask_address: str | None = DASK_ADDRESS,
    resume: bool = RESUME, overwrite: bool = OVERWRITE, skip_bad: bool = SKIP_BAD,
    shard_frames: int = SHARD, quiet: bool = QUIET, progress: bool | None = PROGRESS,
    lidar_height: int = LIDAR_H, lidar_width: int = LIDAR_W, fov_up: float = FOV_UP, fov_down: float = FOV_DOWN,
    min_range: float = MIN_RANGE, max_range: float = MAX_RANGE, depth_jump: float = DEPTH_JUMP,
    rgb_height: int = RGB_H, rgb_width: int = RGB_W,
) -> None:
    """KITTI odometry (+ raw OXTS for IMU) -> store."""
    from admbench.preprocess.readers.kitti import open_kitti

    check_engine(engine, dask_address)
    inputs = [odometry_root, raw, mapping]
    check_out(out, overwrite, inputs)
    streams = comma_list(sensors)
    spec = open_kitti(odometry_root, wanted_sequences(sequences, seq, sequence, "00,05"), raw_root=raw,
                      sensors=streams, mapping=mapping, imu_source=imu_source,
                      allow_missing_imu=allow_missing_imu, imu_max_gap=imu_max_gap)
    params: dict[str, Any] = {}
    if "lidar" in streams:
        params["lidar"] = lidar_params(lidar_height, lidar_width, fov_up, fov_down, min_range, max_range, depth_jump)
    if "rgb" in streams:
        params["rgb"] = rgb_params(rgb_height, rgb_width)
    run_store(spec, out, params, workers=workers, resume=resume, overwrite=overwrite, skip_bad=skip_bad,
              shard_frames=shard_frames, progress=show_progress(quiet, progress), engine=engine,
              dask_address=dask_address, inputs=inputs)


def carla_keys(named: dict[str, str | None], key: list[str] | None) -> dict[str, str]:
    """The common_data.pkl keys and folder names given: the named options, then every --key FIELD=NAME."""
    from admbench.errors import ConfigError

    keys = {name: v for name, v in named.items() if v is not None}
    for item in key or []:
        if "=" not in item:
            raise ConfigError(f"--key expects FIELD=NAME, got {item!r}")
        field, name = item.split("=", 1)
        keys[field.strip()] = name.strip()
    return keys


def carla_loc(
    root: Path = typer.Argument(..., help="CARLA-Loc root holding <Town>/common_data.pkl folders."),
    out: Path = OUT,
    towns: str | None = typer.Option(None, "--towns", help="Comma list (default: every town folder found)."),
    weathers: str | None = typer.Option(None, "--weathers", help=f"Comma list (default: {','.join(WEATHERS)} found)."),
    dynamics: str | None = typer.Option(None, "--dynamics", help=f"Comma list of {','.join(DYNAMICS)} (default: "
                                           "both found)."),
    sensors: str = section_option(CarlaLocReader, "sensors", "--sensors"),
    test_towns: str = section_option(CarlaLocReader, "test_towns", "--test-towns"),
    gt_key: str | None = typer.Option(None, "--gt-key", help="common_data.pkl key of the ground truth (default gt)."),
    imu_key: str | None = typer.Option(None, "--imu-key", help="common_data.pkl key of the IMU (default imu)."),
    lidar_key: str | None = typer.Option(None, "--lidar-key", help="common_data.pkl key of the LiDAR stamps "
                                         "(default lidar)."),
    cam_key: str | None = typer.Option(None, "--cam-key", help="common_data.pkl key of the left camera stamps "
                                       "(default cam_left)."),
    radar_key: str | None = typer.Option(None, "--radar-key", help="common_data.pkl key of the radar stamps (default "
                                         "radar)."),
    lidar_dir: str | None = typer.Option(None, "--lidar-dir", help="LiDAR folder name (default lidar)."),
    radar_dir: str | None = typer.Option(None, "--radar-dir", help="Radar folder name (default radar)."),
    camera_dir: str | None = typer.Option(None, "--camera-dir", help="Left camera folder name (default stereo_l)."),
    key: list[str] | None = typer.Option(None, "--key", help="Any key as FIELD=NAME, e.g. gt_location=loc "
                                         "(repeatable)."),
    input_handedness: str = section_option(CarlaLocReader, "input_handedness", "--input-handedness"),
    flip_gyro: bool = typer.Option(False, "--flip-gyro", help="Flip the gyro (x, z) when it alone is in the other "
                                   "handedness."),
    handedness_check: str = section_option(CarlaLocReader, "handedness_check", "--handedness-check"),
    imu_warmup: int = section_option(CarlaLocReader, "imu_warmup", "--imu-warmup", min=0),
    count_mismatch: str = section_option(CarlaLocReader, "count_mismatch", "--count-mismatch"),
    lidar_height: int | None = typer.Option(None, "--lidar-height", help="Range-image rows = channels (default: "
                                            "estimated)."),
    lidar_width: int | None = typer.Option(None, "--lidar-width", help="Range-image columns (default: estimated)."),
    fov_up: float | None = typer.Option(None, "--fov-up", help="Range-image upper FOV, degrees (default: estimated)."),
    fov_down: float | None = typer.Option(None, "--fov-down", help="Range-image lower FOV, degrees (default: "
                                          "estimated)."),
    radar_x_min: float = section_option(RadarGrid, "x_min", "--radar-x-min"),
    radar_x_max: float = section_option(RadarGrid, "x_max", "--radar-x-max"),
    radar_y_min: float = section_option(RadarGrid, "y_min", "--radar-y-min"),
    radar_y_max: float = section_option(RadarGrid, "y_max", "--radar-y-max"),
    radar_resolution: float = section_option(RadarGrid, "resolution", "--radar-resolution"),
    radar_density: str = section_option(RadarGrid, "density", "--radar-density"),
    workers: int = WORKERS, engine: str = ENGINE, dask_address: str | None = DASK_ADDRESS,
    resume: bool = RESUME, overwrite: bool = OVERWRITE, skip_bad: bool = SKIP_BAD,
    shard_frames: int = SHARD, quiet: bool = QUIET, progress: bool | None = PROGRESS,
    min_range: float = MIN_RANGE, max_range: float = MAX_RANGE, depth_jump: float = DEPTH_JUMP,
    rgb_height: int = RGB_H, rgb_width: int = RGB_W,
) -> None:
    """CARLA-Loc (towns x weathers x dynamics, radar BEV with Doppler) -> store."""
    from admbench.preprocess.readers.carla_loc import open_carla_loc

    check_engine(engine, dask_address)
    check_out(out, overwrite, [root])
    keys = carla_keys({"gt": gt_key, "imu": imu_key, "lidar": lidar_key, "cam_left": cam_key, "radar": radar_key,
                       "lidar_dir": lidar_dir, "radar_dir": radar_dir, "camera_dir": camera_dir}, key)
    streams = comma_list(sensors)
    spec = open_carla_loc(root, towns=comma_list(towns) if towns else None,
                          weathers=comma_list(weathers) if weathers else None,
                          dynamics=comma_list(dynamics) if dynamics else None, sensors=streams, keys=keys,
                          test_towns=comma_list(test_towns), input_handedness=input_handedness, flip_gyro=flip_gyro,
                          handedness_check=handedness_check, imu_warmup=imu_warmup, count_mismatch=count_mismatch,
                          lidar_channels=lidar_height, lidar_fov_up=fov_up, lidar_fov_down=fov_down,
                          lidar_width=lidar_width)
    for town, layout in spec.attrs["common_data_layout"].items():
        typer.echo(f"{town}/common_data.pkl: {layout}", err=True)
    params: dict[str, Any] = {}
    if "lidar" in streams:   # the range image's H, W and FOV: the reader's (the options above, else estimated)
        params["lidar"] = {"min_range": min_range, "max_range": max_range, "max_depth_jump": depth_jump}
    if "rgb" in streams:
        params["rgb"] = rgb_params(rgb_height, rgb_width)
    if "radar" in streams:
        params["radar"] = asdict(RadarGrid(x_min=radar_x_min, x_max=radar_x_max, y_min=radar_y_min,
                                           y_max=radar_y_max, resolution=radar_resolution, density=radar_density))
    run_store(spec, out, params, workers=workers, resume=resume, overwrite=overwrite, skip_bad=skip_bad,
              shard_frames=shard_frames, progress=show_progress(quiet, progress), engine=engine,
              dask_address=dask_address, inputs=[root])


def rosbag(
    bags: list[Path] = typer.Argument(..., help="ROS1 .bag file(s) or ROS2 bag folder(s) (sqlite3 or mcap); one "
                                      "sequence each, named after the bag."),
    out: Path = OUT,
    lidar_topic: str = section_option(RosbagReader, "lidar_topic", "--lidar-topic"),
    imu_topic: str | None = typer.Option(None, "--imu-topic", help="sensor_msgs/Imu topic."),
    camera_topic: str | None = typer.Option(None, "--camera-topic", help="sensor_msgs/Image topic (mono8, rgb8, "
                                            "bgr8)."),
    gt: Path | None = typer.Option(None, "--gt", help="Ground truth: TUM file (matched by stamp) or KITTI file "
                                      "(one pose per sweep)."),
    gt_topic: str | None = typer.Option(None, "--gt-topic", help="Ground-truth topic: nav_msgs/Odometry, "
                                           "geometry_msgs/PoseStamped or PoseWithCovarianceStamped."),
    extrinsics: Path | None = typer.Option(None, "--extrinsics", help="YAML with T_body_lidar, T_body_imu, "
                                              "T_body_camera (4x4 each)."),
    names: str | None = typer.Option(None, "--names", help="Comma list of sequence names, one per bag "
                                        "(default: the bag names)."),
    imu_max_gap: float = IMU_MAX_GAP,
    workers: int = WORKERS, resume: bool = RESUME, overwrite: bool = OVERWRITE, skip_bad: bool = SKIP_BAD,
    shard_frames: int = SHARD, quiet: bool = QUIET, progress: bool | None = PROGRESS,
    lidar_height: int = LIDAR_H, lidar_width: int = LIDAR_W, fov_up: float = FOV_UP, fov_down: float = FOV_DOWN,
    min_range: float = MIN_RANGE, max_range: float = MAX_RANGE, depth_jump: float = DEPTH_JUMP,
    rgb_height: int = RGB_H, rgb_width: int = RGB_W,
) -> None:
    """ROS bags (LiDAR clock; IMU, camera and ground truth matched by stamp) -> store."""
    from admbench.preprocess.readers.rosbag import open_rosbag

    inputs = [*bags, gt, extrinsics]
    check_out(out, overwrite, inputs)
    spec = open_rosbag(bags, lidar_topic=lidar_topic, imu_topic=imu_topic, camera_topic=camera_topic,
                       gt_path=gt, gt_topic=gt_topic, extrinsics=extrinsics,
                       names=comma_list(names) if names else None, imu_max_gap=imu_max_gap)
    streams = spec.attrs["params"]["sensors"]
    params: dict[str, Any] = {"lidar": lidar_params(lidar_height, lidar_width, fov_up, fov_down, min_range,
                                                    max_range, depth_jump)}
    if "rgb" in streams:
        params["rgb"] = rgb_params(rgb_height, rgb_width)
    run_store(spec, out, params, workers=workers, resume=resume, overwrite=overwrite, skip_bad=skip_bad,
              shard_frames=shard_frames, progress=show_progress(quiet, progress), inputs=inputs)


#: Format commands of the group: name -> function. Another format adds one entry.
FORMATS = {"kitti": kitti, "carla-loc": carla_loc, "rosbag": rosbag}

group = typer.Typer(help="Raw dataset -> versioned, resumable Zarr store.", no_args_is_help=True)


def register(app: typer.Typer) -> None:
    for name, fn in FORMATS.items():
        group.command(name)(fn)
    app.add_typer(group, name="preprocess")
