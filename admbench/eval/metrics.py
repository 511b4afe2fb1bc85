"""Every metric admbench reports, in one registry: its key, unit, table header and decimals, how it is read from
one sequence's results, and how it pools over sequences and over runs (seeds).

The eval JSON, the multi-run aggregate, the terminal tables, the paper's tables and every summary dict
(training validation, the demo's `summary.json`, the routing experiment, the KISS-ICP step) read metrics from
here, so a new metric is one `Metric` entry in `METRICS` (plus its function): it then shows in those outputs and
can be named as a table's `metric:` in a results spec.

How a metric pools over sequences (`over_sequences`):

- ``"segments"`` (t_rel, r_rel): the KITTI devkit's rule, one mean over the drift segments of all the sequences
  together (`admbench.eval.kitti_drift.pool`), so a longer sequence weighs more;
- ``"mean"`` (ATE, RPE): the plain mean of the per-sequence values (the paper's "Avg."), each sequence weighing
  the same; the eval JSON's `pooled` block instead gives the RMSE over every frame / pair of all sequences
  (`pooled_rmse`, for the metrics that have `stats`).

A table's derived columns: "overall" is the plain mean of its sequence columns for every metric (NaN when one
is, the paper's definition), "pooled" pools every sequence of the columns by the metric's own rule, "Avg." is the
plain mean of the columns that have a value. Over runs (seeds) every metric is summarised alike: mean, sample
standard deviation (ddof 1), min, max and count of the runs' finite values (`admbench.seed_sets.aggregate`),
the pooled value of a seed set being the aggregate of each run's own pooled value.

Light on purpose (numpy only): `admbench eval` imports it on every run.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

SEGMENTS = "segments"
MEAN = "mean"
#: The drift segment count that summaries carry beside the drift metrics (not a metric: it has no unit or mean).
SEGMENT_COUNT = "drift_segments"


@dataclass(frozen=True)
class Metric:
    """One reported metric. ``value`` reads it (in ``unit``) from a `SequenceResult`, None where undefined."""

    key: str                  #: its key in the eval JSON and the multi-run aggregate (``ate_raw_rmse_m``)
    summary_key: str          #: its key in summary dicts: validation, demo, routing (``ate_raw_m``)
    name: str                 #: terminal header (``{align}`` is replaced by the eval's alignment)
    unit: str                 #: unit of ``value``
    value: Callable[[Any], float | None]
    over_sequences: str       #: SEGMENTS or MEAN (module docstring)
    table_label: str = ""     #: header in the paper's tables (before the unit); "" for a layout's only metric
    table_label_tex: str = ""
    table_unit: str = ""      #: unit of the tables' cells ("" = ``unit``)
    table_scale: float = 1.0  #: ``value`` x this = the tables' cell (m -> mm: 1000)
    decimals: int = 2         #: as the tables print it
    of_segments: Callable[[Any], float] | None = None   #: SEGMENTS: the value of pooled `DriftSegments`
    stats: Callable[[Any], dict | None] | None = None   #: evo's statistics dict (rmse, count), where it has one
    aligned: bool = False     #: an SE(3)-aligned value: the tables mark its rows with *

    @property
    def header(self) -> str:
        """The paper tables' header of one of a column's values: ``t_rel (%)``."""
        return f"{self.table_label} ({self.table_unit or self.unit})"

    def terminal_header(self, align: str = "se3") -> str:
        return f"{self.name.format(align=align)} ({self.unit})"

    def table_value(self, sequence) -> float | None:
        """The value of one sequence in the tables' unit."""
        v = self.value(sequence)
        return v if v is None or self.table_scale == 1.0 else self.table_scale * v


def _ate_aligned(s) -> float | None:
    return s.ate_aligned["rmse"] if s.ate_aligned else None


#: The registry, in the order every output lists the metrics.
METRICS: dict[str, Metric] = {m.key: m for m in (
    Metric("ate_raw_rmse_m", "ate_raw_m", "ATE raw", "m", lambda s: s.ate_raw["rmse"], MEAN,
           stats=lambda s: s.ate_raw),
    Metric("ate_aligned_rmse_m", "ate_aligned_m", "ATE {align}", "m", _ate_aligned, MEAN,
           stats=lambda s: s.ate_aligned, aligned=True),
    Metric("rpe_translation_rmse_m", "rpe_translation_m", "RPE t", "m", lambda s: s.rpe["translation"]["rmse"], MEAN,
           table_label="RPE_t", table_label_tex=r"RPE$_t$", table_unit="mm", table_scale=1000.0,
           stats=lambda s: s.rpe["translation"]),
    Metric("rpe_rotation_rmse_deg", "rpe_rotation_deg", "RPE r", "deg", lambda s: s.rpe["rotation"]["rmse"], MEAN,
           table_label="RPE_r", table_label_tex=r"RPE$_r$", decimals=3, stats=lambda s: s.rpe["rotation"]),
    Metric("t_rel_percent", "t_rel_percent", "t_rel", "%", lambda s: s.drift.t_rel_percent, SEGMENTS,
           table_label="t_rel", table_label_tex=r"$t_{\text{rel}}$", of_segments=lambda d: d.t_rel_percent),
    Metric("r_rel_deg_per_100m", "r_rel_deg_per_100m", "r_rel", "deg/100 m", lambda s: s.drift.r_rel_deg_per_100m,
           SEGMENTS, table_label="r", table_label_tex=r"$r$", of_segments=lambda d: d.r_rel_deg_per_100m),
)}

#: The tables' unit of a LaTeX header (only where it differs from the text).
_TEX_UNITS = {"%": r"\%", "deg/100 m": r"$^\circ$/100\,m"}

#: What the held-out summaries hold (the demo's `summary.json` `kitti_test`, the KISS-ICP step), in this order.
HELDOUT_SUMMARY = ("t_rel_percent", "r_rel_deg_per_100m", SEGMENT_COUNT, "ate_raw_m", "ate_aligned_m")
#: What the routing experiment records of each prediction.
ROUTING_SUMMARY = ("t_rel_percent", "r_rel_deg_per_100m", "ate_raw_m")


def metric(key: str) -> Metric:
    """A metric by its key or its summary key."""
    if key in METRICS:
        return METRICS[key]
    for m in METRICS.values():
        if m.summary_key == key:
            return m
    raise KeyError(f"no metric {key!r} (one of {', '.join(METRICS)})")


def tex_header(m: Metric) -> str:
    unit = m.table_unit or m.unit
    return f"{m.table_label_tex or m.table_label} ({_TEX_UNITS.get(unit, unit)})"


def pool_segments(drifts: list):
    """The drift segments of several sequences as one (imported when first needed: the registry stays light)."""
    from admbench.eval.kitti_drift import pool

    return pool(drifts)


def finite_mean(values: Iterable[float | None]) -> float:
    """Plain mean of the finite values (None and NaN skipped), NaN without any: a summary's mean over sequences."""
    vals = [v for v in values if v is not None and not math.isnan(v)]
    return float(np.mean(vals)) if vals else float("nan")


def table_mean(values: Iterable) -> float:
    """The tables' plain mean of the values that are numbers (NaN skipped), summed left to right as the tables
    always have (np.mean adds in another order, which can move the last digit)."""
    vals = [v for v in values if isinstance(v, float) and not math.isnan(v)]
    return float(sum(vals) / len(vals)) if vals else float("nan")


def over_sequences(m: Metric, sequences: list, mean: Callable[[Iterable], float] = finite_mean,
                   scale: bool = False) -> float:
    """``m`` over several sequences' results by its own rule: their pooled segments, or ``mean`` of the values
    (``scale``: in the tables' unit, each value scaled before the mean)."""
    if m.over_sequences == SEGMENTS:
        return m.of_segments(pool_segments([s.drift for s in sequences]))
    return mean([m.table_value(s) if scale else m.value(s) for s in sequences])


def pooled_rmse(stats: list[dict | None]) -> float:
    """One RMSE over every frame / pair of several sequences, from each one's RMSE and count."""
    stats = [s for s in stats if s is not None and s["count"] > 0]
    if not stats:
        return float("nan")
    return float(math.sqrt(sum(s["rmse"] ** 2 * s["count"] for s in stats) / sum(s["count"] for s in stats)))


def pooled_value(m: Metric, result) -> float | None:
    """One run's pooled value of ``m`` (an `EvalResult`): the devkit's pooled drift, the RMSE over all frames /
    pairs for metrics with `stats` (None for the aligned ATE of an eval without alignment), else the plain mean."""
    if m.over_sequences == SEGMENTS:
        return m.of_segments(result.pooled_drift)
    if m.stats is not None:
        if m.aligned and result.params.get("align") == "none":
            return None
        return pooled_rmse([m.stats(s) for s in result.sequences.values()])
    return finite_mean(m.value(s) for s in result.sequences.values())


def summary(result, keys: Iterable[str], skip_nan: bool = True) -> dict[str, float | int]:
    """The summary dict of one `EvalResult`: each key (a summary key, or `SEGMENT_COUNT`) pooled by its rule.

    ``skip_nan=False`` keeps a sequence's NaN in a mean (training validation: a diverged model shows as NaN)."""
    seqs = list(result.sequences.values())
    out: dict[str, float | int] = {}
    for key in keys:
        if key == SEGMENT_COUNT:
            out[key] = result.pooled_drift.count
            continue
        m = metric(key)
        if m.over_sequences == SEGMENTS:
            out[key] = m.of_segments(result.pooled_drift)
        elif skip_nan:
            out[key] = finite_mean(m.value(s) for s in seqs)
        else:
            vals = [v for v in (m.value(s) for s in seqs) if v is not None]
            out[key] = float(np.mean(vals)) if vals else math.nan
    return out


def validation_summary(result) -> dict[str, float | int]:
    """Training validation's metrics: every metric (NaN kept, see `summary`), then the segment count."""
    return summary(result, [m.summary_key for m in METRICS.values()] + [SEGMENT_COUNT], skip_nan=False)


def over_runs(values: Iterable[float]) -> dict[str, Any]:
    """A metric over runs (seeds): mean, sample std, min, max, n of the finite values (and n_nonfinite)."""
    from admbench.seed_sets import aggregate

    return aggregate(values)
