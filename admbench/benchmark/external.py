"""A method outside admbench as one more benchmark row: `--predictions NAME:SENSORS=DIR`.

The method ran on the folders `admbench benchmark export` wrote and left one KITTI trajectory per sequence
(12 numbers per line, the ground truth's cam0 frame and world, one pose per frame) in the same layout:
``DIR/clean/<seq>.txt`` and ``DIR/<condition>/<severity>/cs<N>/<seq>.txt`` (`export.folder_of`). SENSORS is what
the method reads (a sensor set, LO … RLVIO, or sensor names, `lidar+imu`): a condition on no sensor of it is n/a,
as for the built-in rows. Every file the planned cells need is checked before the first cell is computed; a
cell's fingerprint holds the SHA-256 of its files, so a replaced trajectory is scored again.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from admbench.benchmark.export import folder_of
from admbench.benchmark.method_base import Job, Method, Prediction
from admbench.errors import ConfigError, InputError
from admbench.sensor_sets import SENSOR_SETS, SENSORS

_ALIASES = {"camera": "rgb"}
FORM = "NAME:SENSORS=DIR, e.g. orb-slam3:VO=preds/orb or mine:lidar+imu=preds/mine"


def parse_sensors(text: str) -> tuple[str, ...]:
    """A sensor set name (LO … RLVIO) or sensor names joined by + or , (camera = rgb)."""
    if text.upper() in SENSOR_SETS:
        return tuple(SENSOR_SETS[text.upper()])
    names = [_ALIASES.get(s.strip().lower(), s.strip().lower()) for s in re.split(r"[+,]", text) if s.strip()]
    bad = [s for s in names if s not in SENSORS]
    if bad or not names:
        raise ConfigError(f"--predictions: unknown sensor(s) {', '.join(bad) or repr(text)}; give a set "
                          f"({', '.join(SENSOR_SETS)}) or names ({', '.join(SENSORS)}, joined by +)")
    return tuple(dict.fromkeys(names))


def parse_predictions(values: list[str] | None) -> list[tuple[str, tuple[str, ...], Path]]:
    """(name, sensors, folder) of each `--predictions NAME:SENSORS=DIR`."""
    out = []
    for value in values or []:
        head, eq, folder = value.partition("=")
        name, colon, sensors = head.partition(":")
        if not eq or not colon or not name.strip() or not folder.strip():
            raise ConfigError(f"--predictions {value!r}: expected {FORM}")
        if not re.fullmatch(r"[A-Za-z0-9._-]+", name.strip()):
            raise ConfigError(f"--predictions {value!r}: the name may hold letters, digits, '.', '_' and '-' "
                              "(it names the cells' folder)")
        path = Path(folder.strip())
        if not path.is_dir():
            raise ConfigError(f"--predictions {value!r}: {path} is not a folder")
        out.append((name.strip(), parse_sensors(sensors), path))
    return out


class ExternalPredictions(Method):
    """Trajectories another program wrote for the exported conditions, scored as the built-in rows are."""

    def __init__(self, name: str, sensors: tuple[str, ...], folder: Path):
        self.key, self.label, self.sensors, self.folder = f"ext-{name}", name, sensors, Path(folder)
        self.note = f"trajectories read from {folder} (`--predictions`, on `admbench benchmark export`'s folders)"

    def files(self, job: Job) -> dict[str, Path]:
        rel = folder_of(job.condition, job.severity, job.condition_seed)
        return {q: self.folder / rel / f"{q}.txt" for q in job.sequences}

    def check(self, job: Job) -> None:
        """Every trajectory of the cell is there (named by path, condition and seed when not)."""
        for q, path in self.files(job).items():
            if not path.is_file():
                what = "clean data" if job.severity == "-" else \
                    f"{job.condition} {job.severity}, condition seed {job.condition_seed}"
                raise InputError(f"--predictions {self.label}: no trajectory of sequence {q} under {what}", path=path)

    def cell_fingerprint(self, job: Job) -> dict[str, Any]:
        from admbench.digests import file_sha256

        self.check(job)
        return {"folder": str(self.folder.resolve()), "files": {q: file_sha256(p) for q, p in self.files(job).items()}}

    def predict(self, job: Job, replicate: str) -> Prediction:
        from admbench.benchmark.method_base import store_ground_truth
        from admbench.eval.trajectory_io import read_kitti

        gt = store_ground_truth(job.store, job.sequences)
        poses = {}
        for q, path in self.files(job).items():
            poses[q] = read_kitti(path).poses
            if len(poses[q]) != len(gt[q]):
                raise InputError(f"{len(poses[q])} poses for the {len(gt[q])} frames of sequence {q}", path=path)
        return Prediction(poses, gt)
