"""A prediction folder into a recording: predicted trajectory, router weights and per-frame errors.

The folder (`admbench predict`'s output, see `admbench.predict.folder`) holds
`trajectories/<seq>.txt`, `ground_truth/<seq>.txt` and `router_weights/<seq>.parquet`; its completion record
names the stores it was predicted from, so the sensors can be shown beside the prediction.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from admbench.errors import InputError
from admbench.view.frame_errors import frame_errors
from admbench.view.sdk import Recording, ViewerError


@dataclass
class PredictionFolder:
    """A complete prediction folder and its completion record."""

    path: Path
    record: dict[str, Any]

    @property
    def sequences(self) -> list[str]:
        return list(self.record["sequences"])

    def store_for(self, sequence: str) -> Path | None:
        """The store this sequence was predicted from, as the record names it (None when it names none)."""
        for entry in self.record.get("stores") or []:
            if isinstance(entry, dict) and sequence in (entry.get("content_hash") or {}) and entry.get("path"):
                return Path(entry["path"])
        return None


def open_prediction_folder(path: Path) -> PredictionFolder:
    """A complete prediction folder, else a ViewerError saying what the folder is missing."""
    from admbench.predict import folder as pf

    record = pf.read_record(path)
    if record is None:
        raise ViewerError(f"{path}: no {pf.RECORD}: an interrupted (or running) prediction; rerun the same "
                          "admbench predict command to finish it")
    return PredictionFolder(Path(path), record)


def router_weights(folder: Path, sequence: str) -> dict[str, np.ndarray]:
    """{'translation/lidar': (N,) weights, ...} from `router_weights/<seq>.parquet` ({} when there is none)."""
    import pyarrow.parquet as pq

    path = (folder / "router_weights" / sequence).with_suffix(".parquet")
    if not path.is_file():
        return {}
    try:
        table = pq.read_table(path)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is the same to the user
        raise InputError(f"unreadable router weights ({type(exc).__name__}: {exc})", path=path) from None
    return {name: np.asarray(table.column(name).to_numpy(zero_copy_only=False), np.float64)
            for name in table.column_names if name != "frame"}


def log_prediction(rec: Recording, prefix: str, folder: PredictionFolder, sequence: str,
                   times: np.ndarray | None = None, every: int = 1, ground_truth: bool = False) -> int:
    """Log the predicted path, router weights and per-frame errors of ``sequence``; returns its pose count.

    ``ground_truth``: also the folder's ground-truth path (when no store shows it).
    """
    from admbench.eval.trajectory_io import prediction_file, read_kitti
    from admbench.view.store_view import log_path

    pred = read_kitti(prediction_file(folder.path / "trajectories", sequence)).poses
    gt = read_kitti(prediction_file(folder.path / "ground_truth", sequence)).poses
    if len(pred) != len(gt):
        raise InputError(f"{len(pred)} poses but the ground truth beside it has {len(gt)}",
                         path=prediction_file(folder.path / "trajectories", sequence))
    log_path(rec, f"{prefix}/world/prediction", pred, (240, 140, 30))
    if ground_truth:
        log_path(rec, f"{prefix}/world/ground_truth", gt, (60, 200, 80))
    errors = frame_errors(gt, pred)
    weights = router_weights(folder.path, sequence)
    t0 = float(np.nanmin(times)) if times is not None and np.any(np.isfinite(times)) else None
    for k in range(0, len(pred), max(1, int(every))):
        rec.at(k, None if t0 is None or k >= len(times) else float(times[k]) - t0)
        rec.log(f"{prefix}/world/prediction/position", rec.rr.Points3D([pred[k, :3, 3]], colors=[(240, 140, 30)],
                                                                        radii=0.3))
        for name, values in errors.items():
            rec.scalar(f"{prefix}/errors/{name}", values[k])
        for name, values in weights.items():
            if k < len(values):
                rec.scalar(f"{prefix}/router/{name}", values[k])
    return len(pred)
