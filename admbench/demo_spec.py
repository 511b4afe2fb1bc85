"""The demo's results spec (`results_spec.yaml`): its measured rows of the paper's tables, each column mapped to
the demo's sequences by the tables' own layouts (`admbench.eval.tables.layouts`), paths relative to the spec."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import yaml

#: The method name of the demo's model in the tables: which model, and that it is admbench's forms (not the paper's
#: equations, docs/model.md "The paper vs admbench") with the gyro and scan priors (`model.imu_prior`,
#: `model.lidar_prior`), so no reader takes the row for the paper's model.
METHOD = "ADM-Fusion tiny (admbench forms, gyro + scan priors)"
#: What the demo's rows were measured on: they form their own groups, apart from the paper's rows (real data).
DATA = "synthetic"


def kitti_columns(sequences: Sequence[str]) -> dict[str, str]:
    """Table I's sequence columns, each scored on its own sequence when the demo holds it out, else on the
    first held-out one (a smaller demo has fewer)."""
    from admbench.eval.tables.layouts import LAYOUTS

    return {c: (c if c in sequences else sequences[0]) for c in LAYOUTS["kitti_drift"].per_sequence_columns()}


def town_columns(town: str, sequences: Sequence[str]) -> dict[str, str]:
    """The CARLA-Loc tables' condition columns, on ``town``, that the demo has sequences for."""
    from admbench.eval.tables.layouts import TOWN_COLUMNS, carla_sequence

    columns = {c: carla_sequence(c, town) for c in TOWN_COLUMNS}
    return {c: q for c, q in columns.items() if q in sequences}


def write_results_spec(out: Path, settings, pred_kitti: Path, pred_carla: Path, carla_seqs: list[str]) -> Path:
    """Write ``out/results_spec.yaml``: the fine-tuned model and the constant-velocity baseline in Table I, the
    pretrained model in Tables III and IV."""
    s = settings
    rel = lambda p: str(Path(p).relative_to(out))  # noqa: E731
    kitti_cols = kitti_columns(s.kitti_test)
    carla_cols = town_columns(s.carla_test[0], carla_seqs)
    rows = [
        {"table": "kitti_drift", "method": METHOD, "config": s.finetune_sensors,
         "predictions": rel(pred_kitti / "trajectories"), "gt": rel(pred_kitti / "ground_truth"),
         "sequences": kitti_cols},
        {"table": "kitti_drift", "method": "constant velocity", "group": "Baselines",
         "predictions": rel(out / "predictions" / "constant_velocity"), "gt": rel(pred_kitti / "ground_truth"),
         "sequences": kitti_cols},
        {"table": "kitti_drift", "method": "IMU strapdown (ground-truth start)", "group": "Baselines",
         "predictions": rel(out / "predictions" / "imu_strapdown"), "gt": rel(pred_kitti / "ground_truth"),
         "sequences": kitti_cols},
        {"table": "kitti_drift", "method": "gyro + scan alignment (no learning)", "group": "Baselines",
         "predictions": rel(out / "predictions" / "gyro_scan"), "gt": rel(pred_kitti / "ground_truth"),
         "sequences": kitti_cols},
        {"table": "carla_ate", "method": METHOD, "config": s.pretrain_sensors,
         "predictions": rel(pred_carla / "trajectories"), "gt": rel(pred_carla / "ground_truth"),
         "sequences": carla_cols},
        {"table": "rpe", "method": METHOD, "config": s.pretrain_sensors,
         "predictions": rel(pred_carla / "trajectories"), "gt": rel(pred_carla / "ground_truth"),
         "sequences": dict(carla_cols)},
    ]
    for row in rows:
        row["data"] = DATA
    path = out / "results_spec.yaml"
    path.write_text(yaml.safe_dump({"spec_version": 1, "rows": rows}, sort_keys=False))
    return path
