"""`admbench check kitti|carla-loc DIR`: before a long preprocess, what a raw dataset folder holds and lacks.

Exit 0: the default `admbench preprocess` finds everything it needs; 1: something is missing (the report names
each file, the archives to fetch and the preprocess options that still run); 2: bad usage (no such folder).
"""

from __future__ import annotations

from pathlib import Path

import typer

from admbench.config.options import section_option
from admbench.config.preprocess import ImuParams

JSON = typer.Option(False, "--json", help="Print the report as JSON (the same exit status).")


def _finish(report, as_json: bool) -> None:
    from admbench import json_io

    typer.echo(json_io.dumps(report.as_dict(), indent=2) if as_json else report.format())
    if report.exit_code:
        raise typer.Exit(report.exit_code)


def kitti(
    path: Path = typer.Argument(..., help="KITTI odometry 'dataset' folder (sequences/, poses/), or the folder "
                                "holding it."),
    raw: Path | None = typer.Option(None, "--raw", help="KITTI raw root (DATE/DATE_drive_NNNN_{sync,extract}); "
                                    "default: a raw/ folder beside the tree, if any."),
    mapping: Path | None = typer.Option(None, "--mapping", help="Odometry->raw table (devkit format); default: "
                                        "mapping.txt beside the odometry root, else the devkit table."),
    imu_source: str = section_option(ImuParams, "kitti_source", "--imu-source"),
    as_json: bool = JSON,
) -> None:
    """KITTI: frames per sensor, calib, poses, raw drives and OXTS; the archives to fetch."""
    from admbench.check.kitti import check_kitti

    _finish(check_kitti(path, raw=raw, mapping=mapping, imu_source=imu_source), as_json)


def carla_loc(
    root: Path = typer.Argument(..., help="CARLA-Loc root holding <Town>/common_data.pkl folders."),
    key: list[str] | None = typer.Option(None, "--key", help="A key or folder name as preprocess takes it, "
                                         "FIELD=NAME (e.g. camera_dir=cam_l; repeatable)."),
    as_json: bool = JSON,
) -> None:
    """CARLA-Loc: per town and sequence, common_data.pkl and the frame folders; what is missing."""
    from admbench.check.carla_loc import check_carla_loc
    from admbench.cli.preprocess import carla_keys

    _finish(check_carla_loc(root, keys=carla_keys({}, key)), as_json)


group = typer.Typer(help="Before a long preprocess: what a raw dataset folder holds and lacks (exit 1 when "
                    "something is missing).", no_args_is_help=True)


def register(app: typer.Typer) -> None:
    group.command("kitti")(kitti)
    group.command("carla-loc")(carla_loc)
    app.add_typer(group, name="check")
