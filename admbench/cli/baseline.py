"""`admbench baseline kiss-icp`: the classical LiDAR odometry reference, written like a prediction."""

from __future__ import annotations

from pathlib import Path

import typer

from admbench.cli.vocabulary import (
    progress_alias,
    quiet_option,
    seq_alias,
    sequence_alias,
    sequences_option,
    show_progress,
    wanted_sequences,
)
from admbench.errors import ConfigError

DATASETS = ("kitti", "carla-loc", "rosbag")


def open_lidar_dataset(dataset: str, data: list[Path], sequences: list[str] | None, **bag_options):
    """The reader's `DatasetSpec` with the LiDAR stream only (no IMU or images are read)."""
    from admbench.preprocess.readers.carla_loc import open_carla_loc
    from admbench.preprocess.readers.kitti import open_kitti
    from admbench.preprocess.readers.rosbag import open_rosbag

    if dataset not in DATASETS:
        raise ConfigError(f"--dataset must be one of {', '.join(DATASETS)}, got {dataset!r}")
    if dataset != "rosbag" and len(data) != 1:
        raise ConfigError(f"--dataset {dataset} takes one data folder, got {len(data)}")
    if dataset == "kitti":
        return open_kitti(data[0], sequences, sensors=("lidar",))
    if dataset == "carla-loc":
        towns = sorted({s.split("/")[0] for s in sequences}) if sequences else None
        return open_carla_loc(data[0], towns=towns, sensors=("lidar",))
    return open_rosbag(data, sensors=("lidar",), **bag_options)


def kiss_icp_command(
    data: list[Path] = typer.Argument(..., help="Raw data: a KITTI odometry 'dataset' folder, a CARLA-Loc root, "
                                      "or ROS bag file(s) / folder(s)."),
    out: Path = typer.Option(..., "--out", "-o", help="Output folder (trajectories/, ground_truth/, config.yaml)."),
    dataset: str = typer.Option("kitti", "--dataset", help="kitti, carla-loc or rosbag."),
    sequences: list[str] | None = sequences_option("Comma list, e.g. 05,07,10 or Town05 (a CARLA-Loc town "
                                                      "selects all its conditions); default: all."),
    seq: list[str] | None = seq_alias(),
    sequence: list[str] | None = sequence_alias(),
    config: Path | None = typer.Option(None, "--config", help="KISS-ICP YAML configuration file."),
    max_range: float | None = typer.Option(None, "--max-range", help="KISS-ICP data.max_range (m)."),
    min_range: float | None = typer.Option(None, "--min-range", help="KISS-ICP data.min_range (m)."),
    voxel_size: float | None = typer.Option(None, "--voxel-size", help="KISS-ICP mapping.voxel_size (m; "
                                               "default max_range / 100)."),
    deskew: bool = typer.Option(True, "--deskew/--no-deskew", help="Deskew with per-point times where the reader "
                                "has them."),
    kitti_correction: bool | None = typer.Option(None, "--kitti-correction/--no-kitti-correction",
                                                    help="KISS-ICP's KITTI vertical-angle scan correction "
                                                    "(default: on for --dataset kitti only)."),
    lidar_topic: str | None = typer.Option(None, "--lidar-topic", help="rosbag: PointCloud2 topic."),
    gt: Path | None = typer.Option(None, "--gt", help="rosbag: ground-truth TUM/KITTI file."),
    gt_topic: str | None = typer.Option(None, "--gt-topic", help="rosbag: ground-truth odometry/pose topic."),
    extrinsics: Path | None = typer.Option(None, "--extrinsics", help="rosbag: YAML with T_body_lidar (4x4)."),
    quiet: bool = quiet_option("No progress bar (by default one with frames/s)."),
    progress: bool | None = progress_alias(),
) -> None:
    """Run KISS-ICP over the raw LiDAR scans; the result is scored by `admbench eval` like any prediction."""
    from admbench.baseline import run_kiss_icp

    overrides = {k: v for k, v in (("data.max_range", max_range), ("data.min_range", min_range),
                                   ("mapping.voxel_size", voxel_size)) if v is not None}
    if not deskew:
        overrides["data.deskew"] = False
    wanted = wanted_sequences(sequences, seq, sequence)
    bag_options = {k: v for k, v in (("lidar_topic", lidar_topic), ("gt_path", gt), ("gt_topic", gt_topic),
                                              ("extrinsics", extrinsics)) if v is not None}
    if bag_options and dataset != "rosbag":
        raise ConfigError("--lidar-topic / --gt / --gt-topic / --extrinsics apply to --dataset rosbag only")
    spec = open_lidar_dataset(dataset, data, wanted if dataset == "kitti" else None, **bag_options)
    result = run_kiss_icp(spec, out, sequences=wanted if dataset != "kitti" else None, overrides=overrides,
                          config_file=config, kitti_correction=kitti_correction,
                          data_path=", ".join(str(d) for d in data), progress=show_progress(quiet, progress),
                          log=typer.echo)
    typer.echo(f"KISS-ICP: {len(result.sequences)} sequence(s), {result.frames_per_second:.1f} frames/s; "
               f"trajectories in {out / 'trajectories'}; score with: admbench eval {out / 'trajectories'} "
               f"--gt {out / 'ground_truth'}")


def register(app: typer.Typer) -> None:
    baseline = typer.Typer(help="Classical baselines on the raw data (KISS-ICP), written like predictions.",
                           no_args_is_help=True)
    baseline.command("kiss-icp")(kiss_icp_command)
    app.add_typer(baseline, name="baseline")
