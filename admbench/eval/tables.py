"""The paper's result tables (Tables I-V) from a results spec: reported rows from the paper next to
measured rows computed from prediction folders; rendered as Markdown, LaTeX (booktabs) and CSV.

Lower is better for every metric here; the best value of each column is bold within each group,
as in the paper. Reported numbers ship in `data/paper_reported.yaml`.

A measured row's `predictions:` is a prediction folder (an `admbench predict` output or any folder of
trajectory files), a prediction seed set, or a list of prediction folders; a row over several runs holds
`SeedCell`s (mean, std, n over the runs) rendered `mean ± std (n)`, and its mean decides the bold.
Every text cell is escaped for its format (Markdown, LaTeX); CSV text cells that a spreadsheet would
run as a formula (leading `=`, `+`, `-`, `@`) are prefixed with a quote, numbers stay numbers.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from admbench.errors import ConfigError
from admbench.eval.evaluate import EvalResult, evaluate
from admbench.eval.kitti_drift import pool
from admbench.eval.trajectory_io import load_ground_truth, load_predictions
from admbench.sensor_sets import LABELS
from admbench.yaml_io import load_yaml

SPEC_VERSION = 1
CONFIG_GROUPS = LABELS   # a row's config -> its group (`admbench.sensor_sets`, shared with the model)
_CONDITIONS = {"CN": "ClearNoon", "FN": "FoggyNoon", "RN": "RainyNight"}
_DYN = {"S": "static", "D": "dynamic"}


def _carla(col: str) -> str:
    return f"Town05/{_CONDITIONS[col[:2]]}/{_DYN[col[3]]}"


@dataclass(frozen=True)
class Layout:
    """One paper table: its columns (each one value, or a pair of quantities) and default sequences."""

    kind: str
    title: str
    columns: tuple[str, ...]
    pair: tuple[str, ...]              # the two quantities (with units) of each column, () for one value
    sequences: dict                    # column -> default sequence name(s); 'avg'/'overall' are derived
    value_header: str = ""
    note: str = ""
    pair_tex: tuple[str, ...] = ()     # the same in LaTeX
    reported_note: str = ""            # added to the note only when the table shows the paper's rows
    metric: str = ""                   # a spec's own layout: drift, ate or rpe (the paper's are known by kind)

    @property
    def paired(self) -> bool:
        return bool(self.pair)


DRIFT_PAIR = ("t_rel (%)", "r (deg/100 m)")
_DRIFT_PAIR_TEX = (r"$t_{\text{rel}}$ (\%)", r"$r$ ($^\circ$/100\,m)")
RPE_PAIR = ("RPE_t (mm)", "RPE_r (deg)")
_RPE_PAIR_TEX = (r"RPE$_t$ (mm)", r"RPE$_r$ (deg)")


#: Town05 columns of the CARLA-Loc tables (Tables III and IV), in one order: per weather, static then dynamic.
_TOWN_COLS = ("CN(S)", "CN(D)", "FN(S)", "FN(D)", "RN(S)", "RN(D)")
LAYOUTS = {
    "kitti_drift": Layout("kitti_drift", "KITTI drift metrics (t_rel, r_rel) on sequences 05/07/10 and their mean",
                          ("05", "07", "10", "overall", "pooled"), DRIFT_PAIR, {"05": "05", "07": "07", "10": "10"},
                          note="'overall' = plain mean of the per-sequence values, as the paper computes it; "
                               "'pooled' (measured rows only) = mean over all segments of 05/07/10 together "
                               "(KITTI devkit). r in deg/100 m.",
                          pair_tex=_DRIFT_PAIR_TEX, reported_note="Reported rows as printed in the paper."),
    "lio_ate": Layout("lio_ate", "ATE (m) on CARLA-Loc Map05 using the LiDAR-IMU configuration; * = SE(3)-aligned",
                      ("static", "dynamic", "avg"), (),
                      {"static": "Town05/ClearNoon/static", "dynamic": "Town05/ClearNoon/dynamic"}, "ATE (m)",
                      note="Avg. = mean of the columns. * = SE(3)-aligned ATE, otherwise raw (rebased at the first pose)."),
    "carla_ate": Layout("carla_ate", "ATE (m) on CARLA-Loc Town05; CN/FN/RN = Clear Noon/Foggy Noon/Rainy Night, "
                        "S/D = static/dynamic; * = SE(3)-aligned", _TOWN_COLS + ("avg",), (),
                        {c: _carla(c) for c in _TOWN_COLS}, "ATE (m)",
                        note="Avg. = mean of the six conditions. * = SE(3)-aligned ATE, otherwise raw."),
    "rpe": Layout("rpe", "RPE RMSE on Town05 for ADM-Fusion configurations: RLVIO vs LVIO",
                  _TOWN_COLS + ("avg",), RPE_PAIR, {c: _carla(c) for c in _TOWN_COLS}, "RPE",
                  note="RMSE over consecutive frames; RPE_t in mm, RPE_r in deg. Avg. = mean of the six conditions.",
                  pair_tex=_RPE_PAIR_TEX),
    "ablation": Layout("ablation", "Ablation with KITTI-style drift on CARLA-Loc Town05, LiDAR-IMU",
                       ("static", "dynamic", "overall", "pooled"), DRIFT_PAIR,
                       {"static": "Town05/ClearNoon/static", "dynamic": "Town05/ClearNoon/dynamic"},
                       note="'overall' = plain mean of the static and dynamic values, as the paper computes it; "
                            "'pooled' (measured rows only) = mean over all segments of both sequences together "
                            "(KITTI devkit). r in deg/100 m.", pair_tex=_DRIFT_PAIR_TEX),
}
_DERIVED = {"avg", "overall", "pooled"}

#: Table V (LiDAR-IMU, CARLA-Loc Town05): the config overrides (`--set`, on top of model.sensors=LIO) of each
#: row, as the paper ran them. "NN w Attention" is the hybrid (NN router in translation, per-sensor attention
#: in rotation); the temporal-module rows use the NN router; the full model is per-sensor attention.
ABLATION_OVERRIDES = {
    ("ASMoE Router", "Graph Attention Network"): ["model.router_translation=gat", "model.router_rotation=gat"],
    ("ASMoE Router", "Per-Sensor Feature Attention"): ["model.router_translation=feature_attention",
                                                       "model.router_rotation=feature_attention"],
    ("ASMoE Router", "Uncertainty-based"): ["model.router_translation=uncertainty",
                                            "model.router_rotation=uncertainty"],
    ("ASMoE Router", "NN w Attention"): ["model.router_translation=nn", "model.router_rotation=attention"],
    ("ASMoE Router", "Neural Network (NN)"): ["model.router_translation=nn", "model.router_rotation=nn"],
    ("ASMoE Router", "Per-Sensor Attention"): ["model.router_translation=attention",
                                               "model.router_rotation=attention"],
    ("Temporal Module", "Pre-Mamba w Post-GRU"): ["model.router_translation=nn", "model.router_rotation=nn",
                                                  "model.temporal=mamba", "model.post_gru=true"],
    ("Temporal Module", "Pre-Mamba w/o Post-GRU"): ["model.router_translation=nn", "model.router_rotation=nn",
                                                    "model.temporal=mamba", "model.post_gru=false"],
    ("Temporal Module", "Pre-GRU w/o Post-GRU"): ["model.router_translation=nn", "model.router_rotation=nn",
                                                  "model.temporal=gru", "model.post_gru=false"],
    ("Balance Loss", "ADM-Fusion w/o Balance Loss"): ["loss.balance=false"],
    ("Balance Loss", "ADM-Fusion w Balance Loss"): ["loss.balance=true"],
}


@dataclass(frozen=True)
class SeedCell:
    """One cell of a row over several runs: mean, sample std and count of the runs' finite values."""

    mean: float
    std: float
    n: int
    values: tuple = ()

    @classmethod
    def of(cls, values) -> "SeedCell":
        from admbench.seed_sets import aggregate

        vals = tuple(float(v) if _is_num(v) else math.nan for v in values)
        agg = aggregate(vals)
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
        if self.layout.paired:
            return [f"{'Avg.' if c == 'avg' else c} {q}" for c in self.layout.columns for q in self.layout.pair]
        unit = " (m)" if self.layout.value_header.startswith("ATE") else ""
        return [("Avg." if c == "avg" else c) + unit for c in self.layout.columns]


def reported_numbers() -> dict:
    """The paper's numbers (package data)."""
    text = resources.files("admbench.eval").joinpath("data/paper_reported.yaml").read_bytes()
    return load_yaml(text, "admbench/eval/data/paper_reported.yaml")


def _group_name(kind: str, group: str) -> str:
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


def _reported_rows(kind: str) -> list[Row]:
    if kind == "rpe":
        return _reported_rpe_rows()
    data = reported_numbers()[kind]
    rows = []
    for r in data["rows"]:
        cells = []
        for col in LAYOUTS[kind].columns:   # columns the paper does not print (pooled) stay empty
            v = r["values"].get(col, [None, None] if LAYOUTS[kind].paired else None)
            cells.extend(v if isinstance(v, list) else [v])
        rows.append(Row(_group_name(kind, r["group"]), r["method"], "reported", cells, r.get("metric", ""),
                        bool(r.get("aligned", False))))
    return rows


# ---------------------------------------------------------------- spec and measured rows

#: What a spec's own table (`layouts:`) may show per sequence column, and its derived columns.
FREE_METRICS = {"drift": (DRIFT_PAIR, ("overall", "pooled")), "ate": ((), ("avg",)), "rpe": (RPE_PAIR, ("avg",))}
_FREE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$")


def free_layout(name: str, entry: Any, where: str) -> Layout:
    """A table of the user's own sequences (any, any number) and one metric, from a spec's `layouts:` entry
    ``{sequences: [00, 02], metric: drift|ate|rpe, title: ...}``."""
    if not _FREE_NAME.match(str(name)) or name in LAYOUTS:
        raise ConfigError(f"{where}: layout name {name!r} must be letters, digits, - or _ and not one of the "
                          f"paper's tables ({', '.join(LAYOUTS)})")
    if not isinstance(entry, dict) or set(entry) - {"sequences", "metric", "title"}:
        raise ConfigError(f"{where}: layout {name!r} must be a mapping of sequences, metric and (optional) title")
    seqs = entry.get("sequences")
    if not isinstance(seqs, list) or not seqs or not all(isinstance(q, (str, int)) for q in seqs):
        raise ConfigError(f"{where}: layout {name!r}: sequences must be a non-empty list of sequence names")
    seqs = [str(q) for q in seqs]
    derived = set(FREE_METRICS["drift"][1] + FREE_METRICS["ate"][1])
    if len(set(seqs)) != len(seqs) or derived & set(seqs):
        raise ConfigError(f"{where}: layout {name!r}: sequences must be distinct and not named "
                          f"{', '.join(sorted(derived))}")
    metric = entry.get("metric", "drift")
    if metric not in FREE_METRICS:
        raise ConfigError(f"{where}: layout {name!r}: metric must be one of {', '.join(FREE_METRICS)}, got {metric!r}")
    pair, extra = FREE_METRICS[metric]
    notes = {"drift": "'overall' = plain mean of the sequence values; 'pooled' = mean over all their segments "
                      "(KITTI devkit). r in deg/100 m.",
             "ate": "Avg. = mean of the sequences. * = SE(3)-aligned ATE, otherwise raw.",
             "rpe": "RMSE over consecutive frames; RPE_t in mm, RPE_r in deg. Avg. = mean of the sequences."}
    heads = {"drift": "", "ate": "ATE (m)", "rpe": "RPE"}
    titles = {"drift": "KITTI drift (t_rel, r_rel) on {}", "ate": "ATE (m) on {}; * = SE(3)-aligned",
              "rpe": "RPE RMSE on {}"}
    title = entry.get("title") or titles[metric].format(", ".join(seqs))
    return Layout(str(name), str(title), tuple(seqs) + extra,
                  pair, {q: q for q in seqs}, heads[metric], note=notes[metric],
                  pair_tex={"drift": _DRIFT_PAIR_TEX, "rpe": _RPE_PAIR_TEX}.get(metric, ()), metric=metric)


def spec_layouts(spec: dict) -> dict[str, Layout]:
    """The paper's layouts and the spec's own (`layouts:`), by name."""
    return {**LAYOUTS, **spec.get("_layouts", {})}


def load_spec(path: str | Path) -> dict:
    """A results spec (YAML): `spec_version`, optional `gt`, and `rows` naming method, config, table, predictions."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: results spec not found")
    spec = load_yaml(path.read_bytes(), str(path)) or {}
    if not isinstance(spec, dict):
        raise ConfigError(f"{path}: the top level must be a mapping (spec_version, gt, rows)")
    if spec.get("spec_version") != SPEC_VERSION:
        raise ConfigError(f"{path}: spec_version must be {SPEC_VERSION}, got {spec.get('spec_version')!r}")
    own = spec.get("layouts") or {}
    if not isinstance(own, dict):
        raise ConfigError(f"{path}: layouts must map a table name to its sequences and metric")
    spec["_layouts"] = {str(k): free_layout(str(k), v, str(path)) for k, v in own.items()}
    layouts = spec_layouts(spec)
    rows = spec.get("rows") or []
    if not isinstance(rows, list):
        raise ConfigError(f"{path}: rows must be a list")
    for i, row in enumerate(rows, start=1):
        named = f" (method {row['method']!r})" if isinstance(row, dict) and isinstance(row.get("method"), str) else ""
        where = f"{path}: rows[{i}]{named}"
        if not isinstance(row, dict) or not isinstance(spec.get("gt", ""), str) or \
                not all(isinstance(row.get(k, ""), str) for k in ("table", "method", "config", "group", "gt")):
            raise ConfigError(f"{where}: must be a mapping with table, method, config, predictions (and gt) as text")
        for key in ("table", "method", "predictions"):
            if key not in row:
                raise ConfigError(f"{where}: missing '{key}'")
        preds = row["predictions"]
        if not (isinstance(preds, str) and preds) and not (
                isinstance(preds, list) and preds and all(isinstance(p, str) and p for p in preds)):
            raise ConfigError(f"{where}: predictions must be a folder (a prediction folder or seed set) or a "
                              "non-empty list of folders")
        if row["table"] not in layouts:
            raise ConfigError(f"{where}: unknown table {row['table']!r} (one of {', '.join(layouts)}, or a "
                              "table of your own under layouts:)")
        columns = layouts[row["table"]].sequences
        chosen = row.get("sequences")
        if chosen is not None:
            if not isinstance(chosen, dict) or not all(
                    isinstance(v, str) or (isinstance(v, list) and v and all(isinstance(x, str) for x in v))
                    for v in chosen.values()):
                raise ConfigError(f"{where}: sequences must map a column to a sequence name or a list of names")
            unknown = [str(k) for k in chosen if k not in columns]
            if unknown:
                raise ConfigError(f"{where}: sequences names no column {', '.join(map(repr, unknown))} of table "
                                  f"{row['table']!r} (its columns: {', '.join(columns)}); e.g. "
                                  f"sequences: {{'{next(iter(columns))}': '00'}} scores sequence 00 in that column")
        grouped_alone = row["table"] not in ("ablation", "rpe") and row.get("group") and "config" not in row
        if row["table"] != "ablation" and not grouped_alone and row.get("config") not in CONFIG_GROUPS:
            raise ConfigError(f"{where}: config must be one of {', '.join(CONFIG_GROUPS)} (or give a group, e.g. "
                              "Baselines, for a row that is no sensor configuration)")
        if not (row.get("gt") or spec.get("gt")):
            raise ConfigError(f"{where}: no 'gt' (set it on the row or at the top level)")
        base = path.parent
        row["predictions"] = ([str((base / p).resolve()) for p in preds] if isinstance(preds, list)
                              else str((base / preds).resolve()))
        row["gt"] = str((base / (row.get("gt") or spec["gt"])).resolve())
    spec["rows"] = rows
    return spec


def _column_sequences(layout: Layout, row: dict) -> dict[str, list[str]]:
    cols = {c: s for c, s in layout.sequences.items()}
    cols.update(row.get("sequences") or {})
    return {c: ([s] if isinstance(s, str) else list(s)) for c, s in cols.items()}


def _mean(vals: list) -> float:
    vals = [v for v in vals if isinstance(v, float) and not math.isnan(v)]
    return float(sum(vals) / len(vals)) if vals else float("nan")


def _paired_cells(layout: Layout, cols: dict[str, list[str]], seqs: dict) -> list:
    """(t_rel, r) per column: each sequence column pools its own segments; 'overall' is the plain mean of
    those columns (the paper's definition); 'pooled' pools the segments of every column (the devkit's)."""
    per_seq = [c for c in layout.columns if c not in _DERIVED]
    cells: dict[str, list] = {}
    for col in per_seq:
        d = pool([seqs[n].drift for n in cols[col]])
        cells[col] = [d.t_rel_percent, d.r_rel_deg_per_100m]
    cells["overall"] = [float(np.mean([cells[c][k] for c in per_seq])) for k in (0, 1)]  # NaN if one is
    d = pool([seqs[n].drift for n in dict.fromkeys(sum((cols[c] for c in per_seq), []))])
    cells["pooled"] = [d.t_rel_percent, d.r_rel_deg_per_100m]
    return sum((cells[c] for c in layout.columns), [])


def row_group(layout: Layout, row: dict) -> str:
    """A measured row's group: its spec's `group` (ablation groups, or e.g. "Baselines" for rows that are no
    sensor configuration), else the group of its `config`."""
    if row.get("group") and layout.kind != "rpe":
        return row["group"]
    if layout.kind == "ablation" or not row.get("config"):
        return "Measured"
    return _group_name(layout.kind, row["config"])


def _measured_rows(layout: Layout, row: dict, result: EvalResult) -> list[Row]:
    cols = _column_sequences(layout, row)
    seqs = result.sequences
    group = row_group(layout, row)
    if layout.pair == DRIFT_PAIR:
        return [Row(group, row["method"], "measured", _paired_cells(layout, cols, seqs))]

    def per_column(getter) -> list:
        vals = [_mean([getter(seqs[n]) for n in cols[c]]) for c in layout.columns if c not in _DERIVED]
        return vals + [_mean(vals)]

    if layout.kind == "rpe" or layout.metric == "rpe":
        t_mm = per_column(lambda s: 1000.0 * s.rpe["translation"]["rmse"])
        r_deg = per_column(lambda s: s.rpe["rotation"]["rmse"])
        return [Row(group, row["method"], "measured", [v for pair in zip(t_mm, r_deg) for v in pair])]
    return [Row(group, row["method"], "measured", per_column(lambda s: s.ate_raw["rmse"])),
            Row(group, row["method"], "measured", per_column(lambda s: s.ate_aligned["rmse"]), aligned=True)]


def combine_runs(per_run: list[list[Row]], seed_set: bool = False) -> list[Row]:
    """The rows of several runs (or of a seed set) of one spec row as one set of rows whose cells are `SeedCell`s."""
    if len(per_run) == 1 and not seed_set:
        return per_run[0]
    out = []
    for rows in zip(*per_run):
        first = rows[0]
        cells = [SeedCell.of(vals) for vals in zip(*(r.values for r in rows))]
        out.append(Row(first.group, first.method, first.source, cells, first.metric, first.aligned, len(rows)))
    return out


def row_sources(row: dict) -> list:
    """The runs of a spec row's `predictions` (one folder, a seed set, or a list of folders)."""
    from admbench.eval.prediction_folder import resolve_sources

    preds = row["predictions"]
    return resolve_sources(preds if isinstance(preds, list) else [preds])


def build_tables(spec: dict, include_reported: bool = True) -> tuple[list[Table], dict]:
    """Evaluate every measured row of the spec and assemble the tables it touches (in paper order).

    Returns the tables and, per measured row (and run), its predictions, ground truth and the dataset of
    each sequence where recorded (for plots).
    """
    from admbench.eval.plot_plane import record_datasets, store_dataset
    from admbench.eval.prediction_folder import check_pose_counts

    layouts = spec_layouts(spec)
    kinds = [k for k in layouts if any(r["table"] == k for r in spec["rows"])] or list(spec.get("tables", []))
    tables = {k: Table(layouts[k], _reported_rows(k) if include_reported and k in LAYOUTS else []) for k in kinds}
    gt_cache: dict[str, dict] = {}
    loaded = {}
    for row in spec["rows"]:
        layout = layouts[row["table"]]
        names = sorted(set(sum(_column_sequences(layout, row).values(), [])))
        gt_all = gt_cache.setdefault(row["gt"], load_ground_truth(row["gt"]))
        sources = row_sources(row)
        per_run = []
        for source in sources:
            pred = load_predictions(source.trajectories, names)
            check_pose_counts(source, pred)
            result = evaluate(pred, {n: gt_all[n] for n in names if n in gt_all}, align="se3")
            per_run.append(_measured_rows(layout, row, result))
            name = f"{row['method']} ({row.get('config') or row.get('group', '')})"
            gt_dataset = store_dataset(row["gt"])
            datasets = {**(dict.fromkeys(names, gt_dataset) if gt_dataset else {}), **record_datasets(source.record)}
            loaded[name if len(sources) == 1 else f"{name} {source.label}"] = (pred, gt_all, datasets)
        tables[row["table"]].rows.extend(combine_runs(per_run, any(s.seed is not None for s in sources)))
    for table in tables.values():
        order = list(dict.fromkeys(r.group for r in table.rows))
        table.rows.sort(key=lambda r: order.index(r.group))      # stable: reported first within a group
    return list(tables.values()), loaded


# ---------------------------------------------------------------- rendering

def _value(v):
    """The number a cell compares by: a `SeedCell`'s mean, a plain number itself, else None."""
    if isinstance(v, SeedCell):
        return v.mean if v.n else None
    return v if _is_num(v) else None


def _best(table: Table) -> set[tuple[int, int]]:
    """(row, column) cells holding the lowest value of their column within their group (RPE: across the
    configurations, per metric, since that table compares them); a multi-run cell competes with its mean."""
    best = set()
    grouped = table.layout.kind != "rpe"
    for group in dict.fromkeys(r.group for r in table.rows):
        idx = [i for i, r in enumerate(table.rows) if r.group == group or not grouped]
        for metric in dict.fromkeys(table.rows[i].metric for i in idx):
            sub = [i for i in idx if table.rows[i].metric == metric]
            for c in range(len(table.headers)):
                vals = [(_value(table.rows[i].values[c]), i) for i in sub]
                vals = [(v, i) for v, i in vals if v is not None]
                if vals:
                    low = min(v for v, _ in vals)
                    best |= {(i, c) for v, i in vals if v == low}
    return best


def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and not math.isnan(v)


def _decimals(layout: Layout, column: int) -> int:
    """Decimals of a column: RPE_r (deg) needs three, as in the paper; every other value two."""
    return 3 if (layout.kind == "rpe" or layout.metric == "rpe") and column % 2 == 1 else 2


def _fmt(v, decimals: int, pm: str = "±") -> str:
    if v == "fail":
        return "fail"
    if isinstance(v, SeedCell):
        if not v.n:
            return "--"
        return f"{v.mean:.{decimals}f} {pm} {v.std:.{decimals}f} ({v.n})"
    if not _is_num(v):
        return "--"
    return f"{v:.{decimals}f}"


#: Markdown characters that a table cell shows literally only when backslash-escaped (CommonMark lets any
#: ASCII punctuation be escaped, so the escape never shows).
_MD_SPECIALS = set("\\`*_{}[]<>#|$~^&")


#: Line breaks (CommonMark and TeX end a line at CR too), Unicode line separators and other control characters:
#: in a table cell each becomes a space (a raw one would end the row, or stop LaTeX).
_LINE_BREAKING = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029]")


def md_escape(text: str) -> str:
    """``text`` as literal Markdown (a `|` no longer splits the cell, `_`/`*`/`$`/`~` start nothing)."""
    return "".join("\\" + ch if ch in _MD_SPECIALS else ch for ch in _LINE_BREAKING.sub(" ", str(text)))


def _md_label(row: Row) -> str:
    return md_escape(row.method) + ("\\*" if row.aligned else "") + (f" {md_escape(row.metric)}" if row.metric else "")


def to_markdown(table: Table) -> str:
    lay, best = table.layout, _best(table)
    head = ["Method", "Source"] + table.headers
    lines = [f"**{md_escape(lay.title)}**", "", "| " + " | ".join(md_escape(h) for h in head) + " |",
             "|" + "---|" * len(head)]
    group = None
    for i, row in enumerate(table.rows):
        if row.group != group:
            group = row.group
            lines.append(f"| **{md_escape(group)}** |" + " |" * (len(head) - 1))
        cells = []
        for c, v in enumerate(row.values):
            text = _fmt(v, _decimals(lay, c))
            cells.append(f"**{text}**" if (i, c) in best else (f"*{text}*" if v == "fail" else text))
        lines.append("| " + " | ".join([_md_label(row), md_escape(row.source)] + cells) + " |")
    if any(r.multi_run for r in table.rows):
        lines += ["", md_escape("mean ± std (n) = mean, sample standard deviation and number of runs (seeds); "
                                "bold by the mean.")]
    lines += ["", f"_{md_escape(table.note)}_"] if table.note else []
    return "\n".join(lines) + "\n"


_TEX_SPECIALS = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
                 "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
                 "|": r"\textbar{}", "<": r"\textless{}", ">": r"\textgreater{}", "–": "--", "±": r"$\pm$"}


def tex_escape(text: str) -> str:
    """``text`` as literal LaTeX (each special character replaced once, so the escapes never stack)."""
    return "".join(_TEX_SPECIALS.get(ch, ch) for ch in _LINE_BREAKING.sub(" ", str(text)))


_tex = tex_escape


def to_latex(table: Table) -> str:
    lay, best = table.layout, _best(table)
    ncols = 2 + len(table.headers)
    out = [r"\begin{table}[tp]", r"\centering", r"\scriptsize", rf"\caption{{{_tex(lay.title)}}}",
           r"\begin{tabular}{ll" + "c" * len(table.headers) + "}", r"\toprule"]
    if lay.paired:
        out.append(r"\textbf{Method} & \textbf{Source} & " + " & ".join(
            rf"\multicolumn{{2}}{{c}}{{\textbf{{{_tex('Avg.' if c == 'avg' else c)}}}}}" for c in lay.columns) + r" \\")
        out.append("".join(rf"\cmidrule(lr){{{3 + 2 * k}-{4 + 2 * k}}}" for k in range(len(lay.columns))))
        out.append("& & " + " & ".join([" & ".join(lay.pair_tex)] * len(lay.columns)) + r" \\")
    else:
        heads = [_tex(h) for h in table.headers]
        out.append(r"\textbf{Method} & \textbf{Source} & " + " & ".join(rf"\textbf{{{h}}}" for h in heads) + r" \\")
    out.append(r"\midrule")
    group = None
    for i, row in enumerate(table.rows):
        if row.group != group:
            if group is not None:
                out.append(r"\midrule")
            group = row.group
            out += [rf"\multicolumn{{{ncols}}}{{c}}{{\textbf{{{_tex(group)}}}}} \\", r"\midrule"]
        cells = []
        for c, v in enumerate(row.values):
            text = _fmt(v, _decimals(lay, c), pm=r"$\pm$")
            text = r"\textit{fail}" if v == "fail" else text
            cells.append(rf"\textbf{{{text}}}" if (i, c) in best else text)
        label = _tex(row.method) + ("*" if row.aligned else "")
        if row.metric:
            label += " " + _tex(row.metric)
        out.append(" & ".join([label, _tex(row.source)] + cells) + r" \\")
    out += [r"\bottomrule", r"\end{tabular}"]
    notes = [table.note] if table.note else []
    if any(r.multi_run for r in table.rows):
        notes.append("mean ± std (n) = mean, sample standard deviation and number of runs (seeds); bold by the mean.")
    if notes:
        out.append(rf"\par\smallskip{{\footnotesize {_tex(' '.join(notes))}}}")
    out += [rf"\label{{tab:{lay.kind}}}", r"\end{table}"]
    return "\n".join(out) + "\n"


#: A CSV text cell starting with one of these is run as a formula by spreadsheets: it gets a leading quote.
_CSV_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def csv_text(value) -> str:
    """A text cell for CSV, defused when a spreadsheet would read it as a formula (numbers are not text)."""
    text = str(value)
    return "'" + text if text.startswith(_CSV_FORMULA_START) else text


def _csv_number(v) -> str:
    return repr(float(v)) if _is_num(v) else ""


class _CsvRows:
    """A csv writer of rows ending in LF that also quotes a cell holding a CR (csv quotes only the characters of
    its line terminator, and a raw CR ends the row for every CSV reader)."""

    def __init__(self, out: io.StringIO):
        self.out, self.row = out, io.StringIO()
        self.writer = csv.writer(self.row, lineterminator="\r\n")

    def writerow(self, cells) -> None:
        self.row.seek(0)
        self.row.truncate()
        self.writer.writerow(cells)
        self.out.write(self.row.getvalue()[:-2] + "\n")


def to_csv(table: Table) -> str:
    """One line per row; a table with multi-run rows gets `<column> std` and `<column> n` beside each column
    (the column itself holds the mean)."""
    buf = io.StringIO()
    writer = _CsvRows(buf)
    multi = any(r.multi_run for r in table.rows)
    heads = [csv_text(h) for h in table.headers]
    if multi:
        heads = [x for h in heads for x in (h, csv_text(f"{h} std"), csv_text(f"{h} n"))]
    writer.writerow(["table", "group", "method", "aligned", "metric", "source", "runs"] + heads if multi else
                    ["table", "group", "method", "aligned", "metric", "source"] + heads)
    for row in table.rows:
        cells = []
        for v in row.values:
            if isinstance(v, SeedCell):
                cells += [_csv_number(v.mean), _csv_number(v.std) if v.n else "", str(v.n)]
                continue
            cell = v if v == "fail" else _csv_number(v)
            cells += [cell, "", ("1" if row.source == "measured" and _is_num(v) else "")] if multi else [cell]
        text = [csv_text(x) for x in (table.layout.kind, row.group, row.method)]
        lead = text + [int(row.aligned), csv_text(row.metric), csv_text(row.source)]
        writer.writerow(lead + ([row.runs if row.source == "measured" else ""] if multi else []) + cells)
    return buf.getvalue()


RENDERERS = {"md": (to_markdown, ".md"), "latex": (to_latex, ".tex"), "csv": (to_csv, ".csv")}


def render_tables(spec_path: str | Path, out: str | Path | None = None, formats: str = "all",
                  include_reported: bool = True, plot_dir: str | Path | None = None,
                  plot_format: str = "png", plot_mode: str | None = None,
                  plots: list | None = None) -> tuple[list[Table], dict[str, str]]:
    """The tables of a results spec, rendered (``{file name: text}``), written to ``out`` and plotted.

    The one entry point the CLI (`eval --table`) and the demo both call. ``formats``: md, latex, csv or all.
    Trajectory plots are drawn in each sequence's ground plane (``plot_mode`` overrides); the `PlotFile`s
    written are appended to ``plots``.
    """
    from admbench.atomic import write_text_atomic

    chosen = list(RENDERERS) if formats == "all" else [formats]
    if any(f not in RENDERERS for f in chosen):
        raise ConfigError(f"--format must be one of {', '.join(RENDERERS)} or all, got {formats!r}")
    built, loaded = build_tables(load_spec(spec_path), include_reported=include_reported)
    rendered = {f"{t.layout.kind}{RENDERERS[f][1]}": RENDERERS[f][0](t) for t in built for f in chosen}
    if plot_dir is not None and loaded:
        from admbench.eval.plot_plane import choose_planes
        from admbench.eval.plots import plot_drift_by_length, plot_trajectories

        gt_all: dict = {}
        datasets: dict = {}
        for _, gt, recorded in loaded.values():
            gt_all.update(gt)
            datasets.update(recorded)
        methods = {name: pred for name, (pred, _, _) in loaded.items()}
        sequences = list(dict.fromkeys(s for pred in methods.values() for s in pred))
        planes = choose_planes(gt_all, sequences, datasets, plot_mode)
        written = plot_trajectories(gt_all, methods, plot_dir, fmt=plot_format, planes=planes)
        written.append(plot_drift_by_length(gt_all, methods, plot_dir, fmt=plot_format))
        if plots is not None:
            plots.extend(written)
    if out is not None:
        for name, text in rendered.items():
            write_text_atomic(Path(out) / name, text)
    return built, rendered
