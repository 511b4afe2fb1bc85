"""What every benchmark method shares: the cell's `Job`, its `Prediction`, the command's `Inputs` and the
`Method` base class, and the readers every method shares (a store's ground truth, a sensor's stream under the
cell's condition). The methods themselves live in `methods` (the registry), `kiss_images`, `learned` and `external`,
which import this module and nothing of each other's.
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


@dataclass
class Job:
    """What one cell predicts: the store, its sequences, and the condition."""

    store: Path
    sequences: list[str]
    condition: str
    severity: str
    condition_seed: int
    device: str = "cpu"
    scratch: Path | None = None          #: a folder the method may write into (removed after the cell)


@dataclass
class Prediction:
    """One cell's trajectories (T_world_body per frame), ground truth, and router weights where a model has them."""

    poses: dict[str, np.ndarray]
    gt: dict[str, np.ndarray]
    weights: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)   #: seq -> branch -> (N, S)
    sensors: list[str] = field(default_factory=list)                          #: columns of the weights


@dataclass
class Inputs:
    """The command's inputs, as the factories read them."""

    store: Path
    sequences: list[str]
    runs: list[Path] = field(default_factory=list)
    raw: Path | None = None
    seeds: list[int] | None = None
    prior_store: Path | None = None
    say: Callable[[str], None] = print
    predictions: list[tuple[str, tuple[str, ...], Path]] = field(default_factory=list)  #: (name, sensors, DIR)


class Method(abc.ABC):
    """One row of the table; subclasses set the attributes and implement `predict` (abstract: the base has none)."""

    key: str = ""                 #: file-safe identity (cell folder name)
    label: str = ""               #: row name in the tables
    sensors: tuple[str, ...] = ()
    learned: bool = False
    clean_only: bool = False      #: scored on clean data only (its input cannot take the conditions)
    replicates: tuple[str, ...] = ("-",)
    note: str = ""

    def fingerprint(self, replicate: str) -> dict[str, Any]:
        """What the cell's result depends on besides the job (a changed fingerprint recomputes the cell)."""
        return {}

    def cell_fingerprint(self, job: Job) -> dict[str, Any]:
        """What one cell's result depends on that varies with the cell (an external method's files for that
        condition, a model's device); checked before the first cell is computed, so a missing input is an error
        then, not halfway through."""
        return {}

    @abc.abstractmethod
    def predict(self, job: Job, replicate: str) -> Prediction:
        """The method's trajectories (and router weights, where it has a router) on the job's conditioned data."""


def store_ground_truth(store: Path, sequences: list[str]) -> dict[str, np.ndarray]:
    from admbench.store import open_store

    s = open_store(store, verify=False)
    return {q: s[q].read("pose") for q in sequences}


def degraded_stream(view, job: Job, ctx, sensor: str, array: str, valid_name: str) -> tuple[np.ndarray, np.ndarray]:
    """One sequence's ``array`` under the cell's condition (as the learned model's input is degraded) and its
    validity with the frames the condition removes marked invalid."""
    from admbench.degrade import conditions

    raw = conditions.apply(job.condition, job.severity, sensor, view.read(array).astype(np.float32),
                           np.arange(len(view)), ctx)
    valid = view.read(valid_name).astype(bool) if valid_name in view else np.ones(len(view), bool)
    gone = conditions.masked_frames(job.condition, job.severity, sensor, ctx)
    return raw, valid if gone is None else valid & ~gone
