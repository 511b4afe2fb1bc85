"""The paper's result tables (Tables I-V) from a results spec: reported rows from the paper next to
measured rows computed from prediction folders; rendered as Markdown, LaTeX (booktabs) and CSV.

Lower is better for every metric here; the best value of each column is bold within each group,
as in the paper. Reported numbers ship in `data/paper_reported.yaml`.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from admbench.config_types import yaml_problem
from admbench.errors import ConfigError
from admbench.eval.evaluate import EvalResult, evaluate
from admbench.eval.kitti_drift import pool
from admbench.eval.trajectory_io import load_ground_truth, load_predictions

SPEC_VERSION = 1
CONFIG_GROUPS = {"LIO": "LiDAR–IMU", "VIO": "Vision–IMU", "LVIO": "LiDAR–Vision–IMU",
                 "RLVIO": "Radar–LiDAR–Vision–IMU", "LO": "LiDAR only (classical)"}
_CONDITIONS = {"CN": "ClearNoon", "FN": "FoggyNoon", "RN": "RainyNight"}
_DYN = {"S": "static", "D": "dynamic"}


def _carla(col: str) -> str:
    return f"Town05/{_CONDITIONS[col[:2]]}/{_DYN[col[3]]}"


@dataclass(frozen=True)
class Layout:
    """One paper table: its columns (each either one value or a (t_rel, r) pair) and default sequences."""

    kind: str
    title: str
    columns: tuple[str, ...]
    paired: bool                       # columns hold (t_rel %, r deg/100 m)
    sequences: dict                    # column -> default sequence name(s); 'avg'/'overall' are derived
    value_header: str = ""
    note: str = ""


_TOWN_COLS_III = ("CN(S)", "FN(S)", "RN(S)", "CN(D)", "FN(D)", "RN(D)")
_TOWN_COLS_IV = ("CN(S)", "CN(D)", "FN(S)", "FN(D)", "RN(S)", "RN(D)")
LAYOUTS = {
    "kitti_drift": Layout("kitti_drift", "KITTI drift metrics (t_rel, r_rel) on sequences 05/07/10 and their mean",
                          ("05", "07", "10", "overall", "pooled"), True, {"05": "05", "07": "07", "10": "10"},
                          note="'overall' = plain mean of the per-sequence values, as the paper computes it; "
                               "'pooled' (measured rows only) = mean over all segments of 05/07/10 together "
                               "(KITTI devkit). Reported rows as printed in the paper. r in deg/100 m."),
    "lio_ate": Layout("lio_ate", "ATE (m) on CARLA-Loc Map05 using the LiDAR-IMU configuration; * = SE(3)-aligned",
                      ("static", "dynamic", "avg"), False,
                      {"static": "Town05/ClearNoon/static", "dynamic": "Town05/ClearNoon/dynamic"}, "ATE (m)",
                      note="Avg. = mean of the columns. * = SE(3)-aligned ATE, otherwise raw (rebased at the first pose)."),
    "carla_ate": Layout("carla_ate", "ATE (m) on CARLA-Loc Town05; CN/FN/RN = Clear Noon/Foggy Noon/Rainy Night, "
                        "S/D = static/dynamic; * = SE(3)-aligned", _TOWN_COLS_III + ("avg",), False,
                        {c: _carla(c) for c in _TOWN_COLS_III}, "ATE (m)",
                        note="Avg. = mean of the six conditions. * = SE(3)-aligned ATE, otherwise raw."),
    "rpe": Layout("rpe", "RPE RMSE on Town05 for ADM-Fusion configurations: RLVIO vs LVIO",
                  _TOWN_COLS_IV + ("avg",), False, {c: _carla(c) for c in _TOWN_COLS_IV}, "RPE",
                  note="Consecutive frames; RPE_t in mm, RPE_r in deg. Avg. = mean of the six conditions."),
    "ablation": Layout("ablation", "Ablation with KITTI-style drift on CARLA-Loc Town05, LiDAR-IMU",
                       ("static", "dynamic", "overall", "pooled"), True,
                       {"static": "Town05/ClearNoon/static", "dynamic": "Town05/ClearNoon/dynamic"},
                       note="'overall' = plain mean of the static and dynamic values, as the paper computes it; "
                            "'pooled' (measured rows only) = mean over all segments of both sequences together "
                            "(KITTI devkit). r in deg/100 m."),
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


@dataclass
class Row:
    group: str
    method: str
    source: str                                   # "reported" | "measured"
    values: list                                  # one cell per flat column: float, "fail" or None
    metric: str = ""
    aligned: bool = False

    @property
    def label(self) -> str:
        return self.method + ("*" if self.aligned else "") + (f" {self.metric}" if self.metric else "")


@dataclass
class Table:
    layout: Layout
    rows: list[Row] = field(default_factory=list)

    @property
    def headers(self) -> list[str]:
        if self.layout.paired:
            return [f"{c} {q}" for c in self.layout.columns for q in ("t_rel (%)", "r (deg/100 m)")]
        unit = " (m)" if self.layout.value_header.startswith("ATE") else ""
        return [("Avg." if c == "avg" else c) + unit for c in self.layout.columns]


def reported_numbers() -> dict:
    """The paper's numbers (package data)."""
    text = resources.files("admbench.eval").joinpath("data/paper_reported.yaml").read_text(encoding="utf-8")
    return yaml.safe_load(text)


def _group_name(kind: str, group: str) -> str:
    if kind == "rpe":
        return group
    return CONFIG_GROUPS.get(group, group)


def _reported_rows(kind: str) -> list[Row]:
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

def load_spec(path: str | Path) -> dict:
    """A results spec (YAML): `spec_version`, optional `gt`, and `rows` naming method, config, table, predictions."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: results spec not found")
    try:
        spec = yaml.safe_load(path.read_bytes().decode("utf-8")) or {}
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({yaml_problem(exc)})") from None
    if not isinstance(spec, dict):
        raise ConfigError(f"{path}: the top level must be a mapping (spec_version, gt, rows)")
    if spec.get("spec_version") != SPEC_VERSION:
        raise ConfigError(f"{path}: spec_version must be {SPEC_VERSION}, got {spec.get('spec_version')!r}")
    rows = spec.get("rows") or []
    if not isinstance(rows, list):
        raise ConfigError(f"{path}: rows must be a list")
    for i, row in enumerate(rows, start=1):
        where = f"{path}: rows[{i}]"
        if not isinstance(row, dict) or not isinstance(spec.get("gt", ""), str) or \
                not all(isinstance(row.get(k, ""), str) for k in ("table", "config", "predictions", "gt")):
            raise ConfigError(f"{where}: must be a mapping with table, method, config, predictions (and gt) as text")
        for key in ("table", "method", "predictions"):
            if key not in row:
                raise ConfigError(f"{where}: missing '{key}'")
        if row["table"] not in LAYOUTS:
            raise ConfigError(f"{where}: unknown table {row['table']!r} (one of {', '.join(LAYOUTS)})")
        if row["table"] != "ablation" and row.get("config") not in CONFIG_GROUPS:
            raise ConfigError(f"{where}: config must be one of {', '.join(CONFIG_GROUPS)}")
        if not (row.get("gt") or spec.get("gt")):
            raise ConfigError(f"{where}: no 'gt' (set it on the row or at the top level)")
        base = path.parent
        row["predictions"] = str((base / row["predictions"]).resolve())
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


def _measured_rows(layout: Layout, row: dict, result: EvalResult) -> list[Row]:
    cols = _column_sequences(layout, row)
    seqs = result.sequences
    group = row.get("group") if layout.kind == "ablation" else _group_name(layout.kind, row["config"])
    group = group or "Measured"
    if layout.paired:
        return [Row(group, row["method"], "measured", _paired_cells(layout, cols, seqs))]

    def per_column(getter) -> list:
        vals = [_mean([getter(seqs[n]) for n in cols[c]]) for c in layout.columns if c not in _DERIVED]
        return vals + [_mean(vals)]

    if layout.kind == "rpe":
        return [Row(group, row["method"], "measured", per_column(lambda s: 1000.0 * s.rpe["translation"]["rmse"]),
                    "rpe_t_mm"),
                Row(group, row["method"], "measured", per_column(lambda s: s.rpe["rotation"]["rmse"]), "rpe_r_deg")]
    return [Row(group, row["method"], "measured", per_column(lambda s: s.ate_raw["rmse"])),
            Row(group, row["method"], "measured", per_column(lambda s: s.ate_aligned["rmse"]), aligned=True)]


def build_tables(spec: dict, include_reported: bool = True) -> tuple[list[Table], dict]:
    """Evaluate every measured row of the spec and assemble the tables it touches (in paper order).

    Returns the tables and, per measured row, its predictions and ground truth (for plots).
    """
    kinds = [k for k in LAYOUTS if any(r["table"] == k for r in spec["rows"])] or list(spec.get("tables", []))
    tables = {k: Table(LAYOUTS[k], _reported_rows(k) if include_reported else []) for k in kinds}
    gt_cache: dict[str, dict] = {}
    loaded = {}
    for row in spec["rows"]:
        layout = LAYOUTS[row["table"]]
        names = sorted(set(sum(_column_sequences(layout, row).values(), [])))
        gt_all = gt_cache.setdefault(row["gt"], load_ground_truth(row["gt"]))
        pred = load_predictions(row["predictions"], names)
        result = evaluate(pred, {n: gt_all[n] for n in names if n in gt_all}, align="se3")
        tables[row["table"]].rows.extend(_measured_rows(layout, row, result))
        loaded[f"{row['method']} ({row.get('config') or row.get('group', '')})"] = (pred, gt_all)
    for table in tables.values():
        order = list(dict.fromkeys(r.group for r in table.rows))
        table.rows.sort(key=lambda r: order.index(r.group))      # stable: reported first within a group
    return list(tables.values()), loaded


# ---------------------------------------------------------------- rendering

def _best(table: Table) -> set[tuple[int, int]]:
    """(row, column) cells holding the lowest value of their column within their group (RPE: across the
    configurations, per metric, since that table compares them)."""
    best = set()
    grouped = table.layout.kind != "rpe"
    for group in dict.fromkeys(r.group for r in table.rows):
        idx = [i for i, r in enumerate(table.rows) if r.group == group or not grouped]
        for metric in dict.fromkeys(table.rows[i].metric for i in idx):
            sub = [i for i in idx if table.rows[i].metric == metric]
            for c in range(len(table.headers)):
                vals = [(table.rows[i].values[c], i) for i in sub if _is_num(table.rows[i].values[c])]
                if vals:
                    low = min(v for v, _ in vals)
                    best |= {(i, c) for v, i in vals if v == low}
    return best


def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and not math.isnan(v)


def _decimals(layout: Layout, row: Row) -> int:
    return 3 if row.metric == "rpe_r_deg" else 2


def _fmt(v, decimals: int) -> str:
    if v == "fail":
        return "fail"
    if not _is_num(v):
        return "--"
    return f"{v:.{decimals}f}"


def to_markdown(table: Table) -> str:
    lay, best = table.layout, _best(table)
    head = ["Method", "Source"] + table.headers
    lines = [f"**{lay.title}**", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    group = None
    for i, row in enumerate(table.rows):
        if row.group != group:
            group = row.group
            lines.append(f"| **{group}** |" + " |" * (len(head) - 1))
        cells = []
        for c, v in enumerate(row.values):
            text = _fmt(v, _decimals(lay, row))
            cells.append(f"**{text}**" if (i, c) in best else (f"*{text}*" if v == "fail" else text))
        lines.append("| " + " | ".join([row.label, row.source] + cells) + " |")
    lines += ["", f"_{lay.note}_"] if lay.note else []
    return "\n".join(lines) + "\n"


def _tex(text: str) -> str:
    for a, b in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_"), ("#", r"\#"),
                 ("–", "--")):
        text = text.replace(a, b)
    return text


def to_latex(table: Table) -> str:
    lay, best = table.layout, _best(table)
    ncols = 2 + len(table.headers)
    out = [r"\begin{table}[tp]", r"\centering", r"\scriptsize", rf"\caption{{{_tex(lay.title)}}}",
           r"\begin{tabular}{ll" + "c" * len(table.headers) + "}", r"\toprule"]
    if lay.paired:
        out.append(r"\textbf{Method} & \textbf{Source} & " + " & ".join(
            rf"\multicolumn{{2}}{{c}}{{\textbf{{{_tex(c)}}}}}" for c in lay.columns) + r" \\")
        out.append("".join(rf"\cmidrule(lr){{{3 + 2 * k}-{4 + 2 * k}}}" for k in range(len(lay.columns))))
        out.append("& & " + " & ".join([r"$t_{\text{rel}}$ (\%) & $r$ ($^\circ$/100\,m)"] * len(lay.columns))
                   + r" \\")
    else:
        heads = [_tex(h).replace("(m)", "(m)") for h in table.headers]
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
            text = _fmt(v, _decimals(lay, row))
            text = r"\textit{fail}" if v == "fail" else text
            cells.append(rf"\textbf{{{text}}}" if (i, c) in best else text)
        label = _tex(row.method) + ("*" if row.aligned else "")
        if row.metric:
            label += " " + {"rpe_t_mm": r"RPE$_t$ (mm)", "rpe_r_deg": r"RPE$_r$ (deg)"}[row.metric]
        out.append(" & ".join([label, row.source] + cells) + r" \\")
    out += [r"\bottomrule", r"\end{tabular}"]
    if lay.note:
        out.append(rf"\par\smallskip{{\footnotesize {_tex(lay.note)}}}")
    out += [rf"\label{{tab:{lay.kind}}}", r"\end{table}"]
    return "\n".join(out) + "\n"


def to_csv(table: Table) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["table", "group", "method", "aligned", "metric", "source"] + table.headers)
    for row in table.rows:
        cells = [v if v == "fail" else ("" if not _is_num(v) else repr(float(v))) for v in row.values]
        writer.writerow([table.layout.kind, row.group, row.method, int(row.aligned), row.metric, row.source] + cells)
    return buf.getvalue()


RENDERERS = {"md": (to_markdown, ".md"), "latex": (to_latex, ".tex"), "csv": (to_csv, ".csv")}


def render_tables(spec_path: str | Path, out: str | Path | None = None, formats: str = "all",
                  include_reported: bool = True, plot_dir: str | Path | None = None,
                  plot_format: str = "png") -> tuple[list[Table], dict[str, str]]:
    """The tables of a results spec, rendered (``{file name: text}``), written to ``out`` and plotted.

    The one entry point the CLI (`eval --table`) and the demo both call. ``formats``: md, latex, csv or all.
    """
    from admbench.atomic import write_text_atomic

    chosen = list(RENDERERS) if formats == "all" else [formats]
    if any(f not in RENDERERS for f in chosen):
        raise ConfigError(f"--format must be one of {', '.join(RENDERERS)} or all, got {formats!r}")
    built, loaded = build_tables(load_spec(spec_path), include_reported=include_reported)
    rendered = {f"{t.layout.kind}{RENDERERS[f][1]}": RENDERERS[f][0](t) for t in built for f in chosen}
    if plot_dir is not None and loaded:
        from admbench.eval.plots import plot_drift_by_length, plot_trajectories

        gt_all: dict = {}
        for _, gt in loaded.values():
            gt_all.update(gt)
        methods = {name: pred for name, (pred, _) in loaded.items()}
        plot_trajectories(gt_all, methods, plot_dir, fmt=plot_format)
        plot_drift_by_length(gt_all, methods, plot_dir, fmt=plot_format)
    if out is not None:
        for name, text in rendered.items():
            write_text_atomic(Path(out) / name, text)
    return built, rendered
