"""The rows of a table: the paper's reported rows (package data), measured rows computed from one run's
`EvalResult` by the layout's metrics, and a row over several runs (seeds) as `SeedCell`s."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources

import numpy as np

from admbench.eval.metrics import metric, over_runs, over_sequences, table_mean
from admbench.eval.tables.layouts import LAYOUTS, Layout
from admbench.eval.tables.spec import CONFIG_GROUPS, column_sequences
from admbench.yaml_io import load_yaml


def is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and not math.isnan(v)


@dataclass(frozen=True)
class SeedCell:
    """One cell of a row over several runs: mean, sample std and count of the runs' finite values."""

    mean: float
    std: float
    n: int
    values: tuple = ()

    @classmethod
    def of(cls, values) -> SeedCell:
        vals = tuple(float(v) if is_number(v) else math.nan for v in values)
        agg = over_runs(vals)
        if not agg["n"]:
            return cls(math.nan, math.nan, 0, vals)
        return cls(agg["mean"], agg["std"], agg["n"], vals)


@dataclass
class Row:
    group: str
    method: str
    source: str                                   # "reported" | "measured"
    values: list                                  # one cell per flat column: float, SeedCell, "fail" or None
    metric: str = ""
    aligned: bool = False
    runs: int = 1                                 # measured rows: how many runs (seeds) the cells aggregate
    data: str = ""                                # measured rows: the data they were measured on, where it is not
                                                  # the paper's (e.g. "synthetic"); such rows compete only with rows
                                                  # of the same data

    @property
    def source_text(self) -> str:
        """The Source column: reported, measured, or measured on other data (``measured, synthetic``)."""
        return f"{self.source}, {self.data}" if self.data else self.source

    @property
    def multi_run(self) -> bool:
        """True for a row whose cells aggregate runs (several, or the seeds of a seed set)."""
        return any(isinstance(v, SeedCell) for v in self.values)

    @property
    def label(self) -> str:
        return self.method + ("*" if self.aligned else "") + (f" {self.metric}" if self.metric else "")


@dataclass
class Table:
    layout: Layout
    rows: list[Row] = field(default_factory=list)

    @property
    def note(self) -> str:
        """The layout's footnote, with what it says of the paper's rows only when they are shown."""
        shown = any(r.source == "reported" for r in self.rows)
        return " ".join(n for n in (self.layout.note, self.layout.reported_note if shown else "") if n)

    @property
    def headers(self) -> list[str]:
        name = lambda c: "Avg." if c == "avg" else c  # noqa: E731
        if self.layout.paired:
            return [f"{name(c)} {q}" for c in self.layout.columns for q in self.layout.pair]
        m = self.layout.cell_metrics[0]
        return [f"{name(c)} ({m.table_unit or m.unit})" for c in self.layout.columns]


# ---------------------------------------------------------------- reported rows

def reported_numbers() -> dict:
    """The paper's numbers (package data)."""
    text = resources.files("admbench.eval").joinpath("data/paper_reported.yaml").read_bytes()
    return load_yaml(text, "admbench/eval/data/paper_reported.yaml")


def group_name(kind: str, group: str) -> str:
    if kind == "rpe":
        return group
    return CONFIG_GROUPS.get(group, group)


#: The paper prints Table IV as one row per metric; here each (config, method) is one row of (RPE_t, RPE_r) pairs.
RPE_METRICS = ("rpe_t_mm", "rpe_r_deg")


def _reported_rpe_rows() -> list[Row]:
    by_method: dict[tuple[str, str], dict[str, dict]] = {}
    for r in reported_numbers()["rpe"]["rows"]:
        by_method.setdefault((r["group"], r["method"]), {})[r["metric"]] = r["values"]
    return [Row(group, method, "reported", [metrics.get(m, {}).get(col) for col in LAYOUTS["rpe"].columns
                                            for m in RPE_METRICS])
            for (group, method), metrics in by_method.items()]


def reported_rows(kind: str) -> list[Row]:
    """The paper's rows of one of its tables."""
    if kind == "rpe":
        return _reported_rpe_rows()
    data = reported_numbers()[kind]
    rows = []
    for r in data["rows"]:
        cells = []
        for col in LAYOUTS[kind].columns:   # columns the paper does not print (pooled) stay empty
            v = r["values"].get(col, [None, None] if LAYOUTS[kind].paired else None)
            cells.extend(v if isinstance(v, list) else [v])
        rows.append(Row(group_name(kind, r["group"]), r["method"], "reported", cells, r.get("metric", ""),
                        bool(r.get("aligned", False))))
    return rows


# ---------------------------------------------------------------- measured rows

def row_group(layout: Layout, row: dict) -> str:
    """A measured row's group: its spec's `group` (ablation groups, or e.g. "Baselines" for rows that are no
    sensor configuration), else the group of its `config`."""
    if row.get("group") and layout.kind != "rpe":
        return row["group"]
    if layout.kind == "ablation" or not row.get("config"):
        return "Measured"
    return group_name(layout.kind, row["config"])


def _cells(layout: Layout, cols: dict[str, list[str]], seqs: dict, key: str) -> dict[str, float]:
    """One metric's value in every column: each sequence column pools its own sequences by the metric's rule
    (segments, or the mean of the values); 'overall' is the plain mean of those columns (the paper's definition,
    NaN when one is), 'pooled' pools every sequence of the columns (the devkit's), 'avg' is the mean of the
    columns that have a value."""
    m = metric(key)
    per_seq = layout.per_sequence_columns()
    of = lambda names: over_sequences(m, [seqs[n] for n in names], mean=table_mean, scale=True)  # noqa: E731
    cells = {c: of(cols[c]) for c in per_seq}
    if "overall" in layout.columns:
        cells["overall"] = float(np.mean([cells[c] for c in per_seq]))
    if "pooled" in layout.columns:
        cells["pooled"] = of(dict.fromkeys(sum((cols[c] for c in per_seq), [])))
    if "avg" in layout.columns:
        cells["avg"] = table_mean([cells[c] for c in per_seq])
    return cells


def measured_rows(layout: Layout, row: dict, result) -> list[Row]:
    """The rows one run of a spec row adds to its table: one per entry of the layout's `rows` (ATE: raw, then
    aligned), each column's metrics side by side."""
    cols = column_sequences(layout, row)
    data = str(row.get("data") or "")
    group = row_group(layout, row) + (f" ({data} data)" if data else "")   # never one group with the paper's rows
    out = []
    for keys in layout.rows:
        cells = {k: _cells(layout, cols, result.sequences, k) for k in keys}
        values = [cells[k][c] for c in layout.columns for k in keys]
        out.append(Row(group, row["method"], "measured", values, aligned=any(metric(k).aligned for k in keys),
                       data=data))
    return out


def combine_runs(per_run: list[list[Row]], seed_set: bool = False) -> list[Row]:
    """The rows of several runs (or of a seed set) of one spec row as one set of rows whose cells are `SeedCell`s."""
    if len(per_run) == 1 and not seed_set:
        return per_run[0]
    out = []
    for rows in zip(*per_run):
        first = rows[0]
        cells = [SeedCell.of(vals) for vals in zip(*(r.values for r in rows))]
        out.append(Row(first.group, first.method, first.source, cells, first.metric, first.aligned, len(rows),
                       first.data))
    return out
