"""`admbench synth kitti|carla-loc -o OUT`: synthetic raw datasets in the real on-disk layouts."""

from __future__ import annotations

from pathlib import Path

import typer

from admbench.cli.vocabulary import (
    RENAMED_OUT,
    out_option,
    positional_out,
    progress_alias,
    quiet_option,
    renamed_command,
    show_progress,
)
from admbench.config.preprocess import WEATHERS
from admbench.errors import InputError
from admbench.synth import sensor_defaults as d
from admbench.synth.kitti_calib import KITTI_IMAGE_SIZE


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError(f"image size {text!r} is not WIDTHxHEIGHT, e.g. 1241x376") from None
    return w, h


def _report(summary: dict) -> None:
    for name, info in summary["sequences"].items():
        typer.echo(f"{name}: {info['frames']} frames" + "".join(
            f", {k}={v}" for k, v in info.items() if k in ("drive", "path_length_m", "mean_points_per_scan")))
    typer.echo(f"wrote {summary['root']} ({summary['frames']} frames in {summary['seconds']:.1f} s, "
               f"{summary['frames_per_second']:.2f} frames/s)")


class _Bar:
    """A tqdm bar per sequence / town, fed by the generators' ``progress(name, done, total)`` callback;
    on Ctrl-C it says where the finished frames are and how to resume."""

    def __init__(self, enabled: bool, out: Path):
        self.enabled, self.bar, self.name, self.out = enabled, None, None, out

    def __call__(self, name: str, done: int, total: int) -> None:
        from tqdm import tqdm

        if name != self.name:
            self.close()
            self.name = name
            self.bar = tqdm(total=total, desc=name, unit="frame", disable=not self.enabled, dynamic_ncols=True)
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self) -> _Bar:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.close()
        if exc_type is KeyboardInterrupt:
            typer.echo(f"interrupted: finished frames are kept in {self.out}.partial; run the same command "
                       "again to resume", err=True)
            raise typer.Exit(130)


QUIET = quiet_option("No progress bar (by default one per sequence / town, with frames/s and ETA).")
SCENE = typer.Option("street", help="street (buildings with facade relief, kerb-side objects, trees, parked and moving "
                     "cars: scan matching is well posed) or tunnel (smooth walls and a ceiling: degenerate along the "
                     "road, on purpose).")
WORKERS = typer.Option(None, "--workers", "-j", help="Processes rendering frames (default: one per core when there "
                       "are at least 40 frames each); the output is the same for any number.")
SHADOWS = typer.Option(d.SHADOWS, help="Cast sun shadows in the camera images (one extra ray per lit pixel).")
MOVING = typer.Option(d.MOVING_PER_KM, help="Moving vehicles per km of road (CARLA-Loc: in the dynamic sequences).")
OVERWRITE = typer.Option(False, "--overwrite", help="Replace OUT if an earlier run of this command wrote it (its "
                         "admbench_output.json marker); any other folder, one holding an input or a symbolic link "
                         "is refused.")


def _world(scene: str, moving_per_km: float):
    """The world options of a named scene (admbench.synth.world.SCENES), refused by name if unknown."""
    from admbench.synth.world import SCENES, WorldOptions

    if scene not in SCENES:
        raise InputError(f"--scene must be one of {', '.join(SCENES)}; got {scene!r}")
    return WorldOptions(scene=scene, moving_per_km=moving_per_km)


def kitti(
    legacy_out: Path | None = positional_out(),
    out: Path = out_option("Output folder (must not exist or be empty); gets odometry/ and raw/."),
    sequences: list[str] = typer.Option([], "--sequences", "-s", help="Odometry sequence ids, two digits, comma "
                                        "list (default 00)."),
    seq: list[str] = typer.Option([], "--seq", hidden=True, help="Older spelling of --sequences."),
    sequence: list[str] = typer.Option([], "--sequence", hidden=True, help="Older spelling of --sequences."),
    frames: int = typer.Option(300, help="Frames per sequence (10 Hz LiDAR sweeps)."),
    seed: int = typer.Option(0, help="Seed of world, trajectory and noise; same seed -> byte-identical output."),
    image_size: str = typer.Option("x".join(map(str, KITTI_IMAGE_SIZE)), help="image_2 size WIDTHxHEIGHT; "
                                   "intrinsics scale with it (KITTI 00-02: 1241x376)."),
    lidar_beams: int = typer.Option(d.KITTI_LIDAR_BEAMS, help="LiDAR beams, HDL-64E elevation profile +2.0..-24.8 "
                                    "deg resampled."),
    lidar_columns: int = typer.Option(d.HDL64E_COLUMNS, help="Firings per beam per revolution (HDL-64E at 10 Hz: "
                                      "2083)."),
    trajectory: Path | None = typer.Option(None, help="KITTI poses file to follow (e.g. real GT 05.txt) "
                                           "instead of a procedural drive."),
    frame_period: float = typer.Option(d.KITTI_FRAME_PERIOD, help="Seconds between frames (KITTI times.txt spacing)."),
    date: str = typer.Option(d.KITTI_RAW_DATE, help="Raw drive date folder YYYY_MM_DD."),
    first_drive: int = typer.Option(1, help="Raw drive number of the first sequence (then +1 per sequence)."),
    shadows: bool = SHADOWS, moving_per_km: float = MOVING, scene: str = SCENE,
    workers: int | None = WORKERS, overwrite: bool = OVERWRITE, quiet: bool = QUIET,
    progress: bool | None = progress_alias(),
    fmt: str = typer.Option("native", "--format", help="native, or also as ROS bags in OUT/bags: rosbag1, "
                            "rosbag2 (sqlite3) or rosbag2-mcap."),
) -> None:
    """KITTI odometry tree (velodyne, image_2, calib.txt, times.txt, poses) + matching raw sync/extract drives."""
    from admbench.cli.vocabulary import wanted_sequences
    from admbench.synth.kitti import generate_kitti
    from admbench.synth.rosbag_writer import FORMATS

    sequences = wanted_sequences(sequences, seq, sequence, example="00,05") or ["00"]
    if fmt not in ("native", *FORMATS):
        raise InputError(f"--format must be native, {', '.join(FORMATS)}; got {fmt!r}")
    with _Bar(show_progress(quiet, progress), out) as bar:
        summary = generate_kitti(out, sequences=tuple(sequences), frames=frames, seed=seed,
                                 image_size=_size(image_size), lidar_beams=lidar_beams, lidar_columns=lidar_columns,
                                 trajectory=trajectory, frame_period=frame_period, date=date,
                                 first_drive=first_drive, shadows=shadows, workers=workers, overwrite=overwrite,
                                 world=_world(scene, moving_per_km), progress=bar)
    _report(summary)
    if fmt != "native":
        from admbench.synth.rosbag_writer import write_kitti_bags

        bags = write_kitti_bags(out / "odometry" / "dataset", out / "raw", out / "bags", fmt)
        typer.echo(f"wrote {len(bags)} {fmt} bag(s) and extrinsics.yaml to {out / 'bags'}")


def carla_loc(
    legacy_out: Path | None = positional_out(),
    out: Path = out_option("Output folder (must not exist or be empty); gets one folder per town."),
    towns: list[str] = typer.Option(["Town01"], "--town", "-t",
                                    help="Town folder name(s) like Town01; repeat for more."),
    frames: int = typer.Option(300, help="Frames per town (10 Hz LiDAR / cameras / radar; IMU and GT at 100 Hz)."),
    weathers: list[str] = typer.Option(list(WEATHERS), "--weather", "-w",
                                       help=f"Weathers to write ({', '.join(WEATHERS)}); repeat."),
    dynamics: list[str] = typer.Option(["static", "dynamic"], "--dynamics", "-d",
                                       help="static and/or dynamic; repeat."),
    seed: int = typer.Option(0, help="Seed of worlds, drives, noise and degradations; same seed -> "
                             "byte-identical output."),
    camera_size: str = typer.Option("x".join(map(str, d.CARLA_CAMERA_SIZE)),
                                    help="Stereo camera size WIDTHxHEIGHT (CARLA default 800x600)."),
    camera_fov: float = typer.Option(d.CARLA_CAMERA_FOV, help="Horizontal camera FOV in degrees (CARLA default 90)."),
    lidar_channels: int = typer.Option(d.CARLA_LIDAR_CHANNELS,
                                       help="LiDAR channels (uniform from upper to lower FOV)."),
    lidar_points_per_second: int = typer.Option(d.CARLA_LIDAR_POINTS_PER_SECOND,
                                                help="LiDAR points per second (2048 per channel at 64 ch, 10 Hz)."),
    lidar_upper_fov: float = typer.Option(d.CARLA_LIDAR_UPPER_FOV, help="LiDAR upper FOV, degrees."),
    lidar_lower_fov: float = typer.Option(d.CARLA_LIDAR_LOWER_FOV, help="LiDAR lower FOV, degrees."),
    shadows: bool = SHADOWS, moving_per_km: float = MOVING, scene: str = SCENE,
    workers: int | None = WORKERS, overwrite: bool = OVERWRITE, quiet: bool = QUIET,
    progress: bool | None = progress_alias(),
) -> None:
    """CARLA-Loc layout: common_data.pkl, LiDAR / seg / radar pickles, stereo PNGs per weather and dynamics."""
    from admbench.synth.carla_loc import CarlaSensors, generate_carla_loc

    w, h = _size(camera_size)
    sensors = CarlaSensors(camera_width=w, camera_height=h, camera_fov=camera_fov, lidar_channels=lidar_channels,
                           lidar_points_per_second=lidar_points_per_second, lidar_upper_fov=lidar_upper_fov,
                           lidar_lower_fov=lidar_lower_fov)
    with _Bar(show_progress(quiet, progress), out) as bar:
        summary = generate_carla_loc(out, towns=tuple(towns), frames=frames, weathers=tuple(weathers),
                                     dynamics=tuple(dynamics), seed=seed, sensors=sensors, shadows=shadows,
                                     world=_world(scene, moving_per_km), workers=workers,
                                     overwrite=overwrite, progress=bar)
    _report(summary)


def register(app: typer.Typer) -> None:
    synth = typer.Typer(help="Generate seeded synthetic raw datasets in the real KITTI / CARLA-Loc layouts.",
                        no_args_is_help=True)
    app.add_typer(synth, name="synth")
    synth.command("kitti", cls=renamed_command(RENAMED_OUT))(kitti)
    synth.command("carla-loc", cls=renamed_command(RENAMED_OUT))(carla_loc)
