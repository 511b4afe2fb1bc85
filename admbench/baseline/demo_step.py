"""The demo's KISS-ICP step: the classical reference on the held-out KITTI-layout sequences and on the
CARLA-Loc test town (LiDAR only), its row in the results spec, and its numbers for summary.json."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

METHOD = "KISS-ICP"
#: CARLA-Loc conditions the demo runs KISS-ICP on (LiDAR only; each condition costs one pass over the drive).
DEMO_WEATHERS = ("ClearNoon",)


@dataclass
class KissIcpDemo:
    """Where the step wrote its trajectories and what it measured."""

    kitti: Path
    carla: Path
    kitti_sequences: list[str]
    carla_sequences: list[str]
    summary: dict[str, Any] = field(default_factory=dict)

    def add_to_spec(self, spec_path: Path) -> None:
        """Append the measured KISS-ICP row of the KITTI drift table to the demo's results spec.

        The CARLA-Loc tables need every condition; the demo runs KISS-ICP on DEMO_WEATHERS only, so its Town05
        numbers go to summary.json, not to a table."""
        from admbench.demo_spec import kitti_columns

        spec = _read_yaml(spec_path)
        rel = lambda p: str(Path(p).relative_to(spec_path.parent))  # noqa: E731
        kitti_cols = kitti_columns(self.kitti_sequences)
        spec["rows"].append({"table": "kitti_drift", "method": METHOD, "config": "LO", "data": "synthetic",
                             "predictions": rel(self.kitti / "trajectories"), "gt": rel(self.kitti / "ground_truth"),
                             "sequences": kitti_cols})
        spec_path.write_text(yaml.safe_dump(spec, sort_keys=False))


def _read_yaml(path: Path) -> Any:
    """A file an earlier demo step wrote (kept for reuse, so possibly edited or damaged since): a bad one is one
    error naming it."""
    from admbench.errors import InputError
    from admbench.yaml_io import load_yaml

    return load_yaml(path.read_bytes(), str(path), error=InputError)


def _scores(folder: Path, sequences: list[str]) -> dict[str, float]:
    from admbench.eval.evaluate import evaluate
    from admbench.eval.metrics import HELDOUT_SUMMARY, summary
    from admbench.eval.trajectory_io import load_ground_truth, load_predictions

    res = evaluate(load_predictions(folder / "trajectories", sequences), load_ground_truth(folder / "ground_truth"))
    return summary(res, HELDOUT_SUMMARY)


def run_demo_kiss_icp(out: Path, kitti_root: Path, carla_root: Path, kitti_test: Sequence[str],
                      carla_test: Sequence[str]) -> KissIcpDemo:
    """Run (or reuse, where config.yaml is there) KISS-ICP into out/predictions/kiss_icp_{kitti,carla}."""
    from admbench.baseline.kiss import run_kiss_icp
    from admbench.preprocess.readers.carla_loc import open_carla_loc
    from admbench.preprocess.readers.kitti import open_kitti

    kitti, carla = out / "predictions" / "kiss_icp_kitti", out / "predictions" / "kiss_icp_carla"
    t0 = time.perf_counter()
    if not (kitti / "config.yaml").is_file():
        run_kiss_icp(open_kitti(kitti_root, list(kitti_test), sensors=("lidar",)), kitti,
                     data_path=str(kitti_root), progress=False)
    if not (carla / "config.yaml").is_file():
        run_kiss_icp(open_carla_loc(carla_root, towns=list(carla_test), weathers=list(DEMO_WEATHERS),
                                    sensors=("lidar",), test_towns=tuple(carla_test)), carla, data_path=str(carla_root),
                     progress=False)
    carla_seqs = sorted(_read_yaml(carla / "config.yaml")["sequences"])
    step = KissIcpDemo(kitti, carla, list(kitti_test), carla_seqs)
    cfg = {name: _read_yaml(folder / "config.yaml") for name, folder in
           (("kitti", kitti), ("carla", carla))}
    step.summary = {"kitti_test": _scores(kitti, list(kitti_test)), "carla_test": _scores(carla, carla_seqs),
                    "frames_per_second": {k: c["frames_per_second"] for k, c in cfg.items()},
                    "kiss_icp_version": cfg["kitti"]["kiss_icp_version"],
                    "seconds_this_run": round(time.perf_counter() - t0, 2)}
    return step
