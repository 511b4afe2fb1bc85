"""Finding CARLA-Loc data on disk: the towns, each town's weather × dynamics sequences, and a sequence's folders.

A town is a folder with a common_data.pkl; a sequence is ``<Town>/<Weather>/<static|dynamic>``. LiDAR scans
live either in the sequence folder (one set per weather) or once per town (``<Town>/lidar/<dynamics>``,
shared by every weather); radar always once per town. A folder the caller asked for and that is missing is
an error that lists what is there.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from admbench.config.preprocess import WEATHERS
from admbench.errors import InputError
from admbench.preprocess.readers.carla_loc.frame_files import child_dirs, sorted_frame_files
from admbench.preprocess.readers.carla_loc.keys import CarlaLocKeys


def find_towns(root: Path, towns: Sequence[str] | None) -> list[str]:
    """The towns asked for (each must exist), else every ``<Town>/common_data.pkl`` under ``root``."""
    present = sorted(p.name for p in root.iterdir() if p.is_dir() and (p / "common_data.pkl").is_file())
    if towns:
        missing = [t for t in towns if not (root / t).is_dir()]
        if missing:
            raise InputError(f"missing town folder(s) {', '.join(missing)}; towns present: "
                             f"{', '.join(present) or 'none'}", path=root)
        return list(towns)
    if not present:
        raise InputError(f"no <Town>/common_data.pkl under this folder (sub-folders: {child_dirs(root)})",
                         path=root)
    return present


def has_sequence(root: Path, town: str, weather: str, dynamics: str, weathers_asked: Sequence[str] | None,
                 dynamics_asked: Sequence[str] | None) -> bool:
    """Whether ``<town>/<weather>/<dynamics>`` exists; missing is an error where the caller asked for it."""
    if (root / town / weather / dynamics).is_dir():
        return True
    asked = (weathers_asked and not (root / town / weather).is_dir()) or (
        dynamics_asked and (root / town / weather).is_dir())
    if asked:
        raise InputError(f"missing sequence folder {weather}/{dynamics}; present in {town}: "
                         f"{child_dirs(root / town)}", path=root / town)
    return False


def no_sequence_error(root: Path, town: str) -> InputError:
    return InputError(f"no <Weather>/<static|dynamic> folders (looked for {', '.join(WEATHERS)}); "
                      f"folders present: {child_dirs(root / town)}", path=root / town)


@dataclass
class SequenceFiles:
    """A sequence's frame files per stream, and where its LiDAR scans came from."""

    lidar_dir: Path
    lidar_source: str  #: "weather" (one set per weather) or "shared" (one per town and dynamics)
    files: dict[str, list[Path]]


def sequence_files(root: Path, town: str, weather: str, dynamics: str, sensors: Sequence[str],
                   keys: CarlaLocKeys) -> SequenceFiles:
    """The LiDAR files, and the camera and radar files where ``sensors`` ask for them, each in frame order."""
    tdir = root / town
    wdir = tdir / weather / dynamics
    weather_lidar = wdir / keys.lidar_dir
    lidar_dir = weather_lidar if weather_lidar.is_dir() else tdir / keys.lidar_dir / dynamics
    if not lidar_dir.is_dir():
        raise InputError(f"no LiDAR folder for {dynamics} (looked for {weather_lidar.relative_to(root)} and "
                         f"{(tdir / keys.lidar_dir / dynamics).relative_to(root)}); folders in {town}: "
                         f"{child_dirs(tdir)}; map it with {keys.option('lidar_dir')}", path=tdir)
    lidar_source = "weather" if lidar_dir == weather_lidar else "shared"
    files = {"lidar": sorted_frame_files(lidar_dir, (".pkl", ".pickle"))}
    if "rgb" in sensors:
        cdir = wdir / keys.camera_dir
        if not cdir.is_dir():
            raise InputError(f"no camera folder {keys.camera_dir!r}; folders here: {child_dirs(wdir)}; map it "
                             f"with {keys.option('camera_dir')}", path=wdir)
        files["rgb"] = sorted_frame_files(cdir, (".png", ".jpg", ".jpeg", ".bmp"))
    if "radar" in sensors:
        rdir = tdir / keys.radar_dir / dynamics
        if not rdir.is_dir():
            raise InputError(f"no radar folder {keys.radar_dir}/{dynamics}; folders in {town}: "
                             f"{child_dirs(tdir)}; map it with {keys.option('radar_dir')} or leave radar out "
                             "with --sensors", path=tdir)
        files["radar"] = sorted_frame_files(rdir, (".pkl", ".pickle"))
    return SequenceFiles(lidar_dir=lidar_dir, lidar_source=lidar_source, files=files)
