"""Evaluation: trajectory IO, ATE/RPE (evo), KITTI drift (devkit protocol), paper tables and plots."""

from admbench.eval.evaluate import EvalResult, SequenceResult, evaluate
from admbench.eval.kitti_drift import DriftSegments, kitti_drift, pool
from admbench.eval.trajectory_io import (
    Trajectory,
    load_ground_truth,
    load_predictions,
    read_kitti,
    read_trajectory,
    read_tum,
    write_kitti,
    write_tum,
)

__all__ = [
    "DriftSegments", "EvalResult", "SequenceResult", "Trajectory", "evaluate", "kitti_drift", "load_ground_truth",
    "load_predictions", "pool", "read_kitti", "read_trajectory", "read_tum", "write_kitti", "write_tum",
]
