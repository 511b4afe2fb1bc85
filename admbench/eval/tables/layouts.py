"""The tables' layouts: the paper's Tables I-V (columns, default sequences, notes), a results spec's own tables
(`layouts:`), and Table V's ablation recipes.

A layout names, per measured row, the metrics of each column by their keys in `admbench.eval.metrics`; headers,
units and decimals come from there. Columns named `avg`, `overall` and `pooled` are derived from the others.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from admbench.config.preprocess import DYNAMICS, WEATHERS
from admbench.errors import ConfigError
from admbench.eval.metrics import METRICS, SEGMENTS, Metric, metric, tex_header

#: The derived columns: Avg. (mean of the columns with a value), overall (plain mean of the columns), pooled.
DERIVED = {"avg", "overall", "pooled"}

#: The metrics of one measured row per column, for each kind of table.
DRIFT_ROWS = (("t_rel_percent", "r_rel_deg_per_100m"),)
ATE_ROWS = (("ate_raw_rmse_m",), ("ate_aligned_rmse_m",))   # raw, then the SE(3)-aligned row marked *
RPE_ROWS = (("rpe_translation_rmse_m", "rpe_rotation_rmse_deg"),)


@dataclass(frozen=True)
class Layout:
    """One table: its columns, the metrics of its measured rows (each column one value, or a pair of quantities)
    and the default sequence(s) of each column."""

    kind: str
    title: str
    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]  # per measured row, the metric keys of every column
    sequences: dict                    # column -> default sequence name(s); 'avg'/'overall'/'pooled' are derived
    note: str = ""
    reported_note: str = ""            # added to the note only when the table shows the paper's rows
    metric: str = ""                   # a spec's own layout: what its `metric:` named

    @property
    def cell_metrics(self) -> tuple[Metric, ...]:
        """The metrics each column shows (those of the first row; every row shows as many)."""
        return tuple(metric(k) for k in self.rows[0])

    @property
    def pair(self) -> tuple[str, ...]:
        """The headers (with units) of the quantities of each column, () for one value per column."""
        return tuple(m.header for m in self.cell_metrics) if self.paired else ()

    @property
    def pair_tex(self) -> tuple[str, ...]:
        return tuple(tex_header(m) for m in self.cell_metrics) if self.paired else ()

    @property
    def paired(self) -> bool:
        return len(self.rows[0]) > 1

    def decimals(self, column: int) -> int:
        """Decimals of a flat column (each metric's own: RPE_r three, as in the paper; the others two)."""
        ms = self.cell_metrics
        return ms[column % len(ms)].decimals

    def per_sequence_columns(self) -> list[str]:
        return [c for c in self.columns if c not in DERIVED]


#: Column abbreviation -> CARLA-Loc name: a weather's capitals (CN = ClearNoon), a dynamics' initial (S = static).
_CONDITIONS = {"".join(c for c in w if c.isupper()): w for w in WEATHERS}
_DYN = {d[0].upper(): d for d in DYNAMICS}
#: Town05 columns of the CARLA-Loc tables (Tables III and IV), in one order: per weather, static then dynamic.
TOWN_COLUMNS = ("CN(S)", "CN(D)", "FN(S)", "FN(D)", "RN(S)", "RN(D)")


def carla_sequence(column: str, town: str = "Town05") -> str:
    """The CARLA-Loc sequence of a Town05 column: ``FN(D)`` -> ``Town05/FoggyNoon/dynamic``."""
    return f"{town}/{_CONDITIONS[column[:2]]}/{_DYN[column[3]]}"


#: KITTI drift table columns (Table I) that are sequences.
KITTI_COLUMNS = ("05", "07", "10")

LAYOUTS = {
    "kitti_drift": Layout("kitti_drift", "KITTI drift metrics (t_rel, r_rel) on sequences 05/07/10 and their mean",
                          KITTI_COLUMNS + ("overall", "pooled"), DRIFT_ROWS, {c: c for c in KITTI_COLUMNS},
                          note="'overall' = plain mean of the per-sequence values, as the paper computes it; "
                               "'pooled' (measured rows only) = mean over all segments of 05/07/10 together "
                               "(KITTI devkit). r in deg/100 m.",
                          reported_note="Reported rows as printed in the paper."),
    "lio_ate": Layout("lio_ate", "ATE (m) on CARLA-Loc Map05 using the LiDAR-IMU configuration; * = SE(3)-aligned",
                      ("static", "dynamic", "avg"), ATE_ROWS,
                      {"static": "Town05/ClearNoon/static", "dynamic": "Town05/ClearNoon/dynamic"},
                      note="Avg. = mean of the columns. * = SE(3)-aligned ATE, otherwise raw "
                           "(rebased at the first pose)."),
    "carla_ate": Layout("carla_ate", "ATE (m) on CARLA-Loc Town05; CN/FN/RN = Clear Noon/Foggy Noon/Rainy Night, "
                        "S/D = static/dynamic; * = SE(3)-aligned", TOWN_COLUMNS + ("avg",), ATE_ROWS,
                        {c: carla_sequence(c) for c in TOWN_COLUMNS},
                        note="Avg. = mean of the six conditions. * = SE(3)-aligned ATE, otherwise raw."),
    "rpe": Layout("rpe", "RPE RMSE on Town05 for ADM-Fusion configurations: RLVIO vs LVIO",
                  TOWN_COLUMNS + ("avg",), RPE_ROWS, {c: carla_sequence(c) for c in TOWN_COLUMNS},
                  note="RMSE over consecutive frames; RPE_t in mm, RPE_r in deg. Avg. = mean of the six conditions."),
    "ablation": Layout("ablation", "Ablation with KITTI-style drift on CARLA-Loc Town05, LiDAR-IMU",
                       ("static", "dynamic", "overall", "pooled"), DRIFT_ROWS,
                       {"static": "Town05/ClearNoon/static", "dynamic": "Town05/ClearNoon/dynamic"},
                       note="'overall' = plain mean of the static and dynamic values, as the paper computes it; "
                            "'pooled' (measured rows only) = mean over all segments of both sequences together "
                            "(KITTI devkit). r in deg/100 m."),
}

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


# ---------------------------------------------------------------- a spec's own tables

#: What a spec's own table (`layouts:`) may name as its `metric:` besides one metric's key: the paper's
#: combinations (rows of metrics per column, derived columns, note, title).
FREE_PRESETS = {
    "drift": (DRIFT_ROWS, ("overall", "pooled"),
              "'overall' = plain mean of the sequence values; 'pooled' = mean over all their segments "
              "(KITTI devkit). r in deg/100 m.", "KITTI drift (t_rel, r_rel) on {}"),
    "ate": (ATE_ROWS, ("avg",), "Avg. = mean of the sequences. * = SE(3)-aligned ATE, otherwise raw.",
            "ATE (m) on {}; * = SE(3)-aligned"),
    "rpe": (RPE_ROWS, ("avg",), "RMSE over consecutive frames; RPE_t in mm, RPE_r in deg. Avg. = mean of the "
            "sequences.", "RPE RMSE on {}"),
}
_FREE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$")


def _one_metric(key: str) -> tuple:
    """A table of one registered metric: rows, derived columns, note and title as its pooling implies."""
    m = METRICS[key]
    if m.over_sequences == SEGMENTS:
        extra, note = ("overall", "pooled"), ("'overall' = plain mean of the sequence values; 'pooled' = mean "
                                              "over all their segments (KITTI devkit).")
    else:
        extra, note = ("avg",), "Avg. = mean of the sequences."
    return ((key,),), extra, note, f"{m.terminal_header()} on {{}}"


def free_layout(name: str, entry: Any, where: str) -> Layout:
    """A table of the user's own sequences (any, any number) and one metric, from a spec's `layouts:` entry
    ``{sequences: [00, 02], metric: drift|ate|rpe|<a metric's key>, title: ...}``."""
    if not _FREE_NAME.match(str(name)) or name in LAYOUTS:
        raise ConfigError(f"{where}: layout name {name!r} must be letters, digits, - or _ and not one of the "
                          f"paper's tables ({', '.join(LAYOUTS)})")
    if not isinstance(entry, dict) or set(entry) - {"sequences", "metric", "title"}:
        raise ConfigError(f"{where}: layout {name!r} must be a mapping of sequences, metric and (optional) title")
    seqs = entry.get("sequences")
    if not isinstance(seqs, list) or not seqs or not all(isinstance(q, (str, int)) for q in seqs):
        raise ConfigError(f"{where}: layout {name!r}: sequences must be a non-empty list of sequence names")
    seqs = [str(q) for q in seqs]
    if len(set(seqs)) != len(seqs) or DERIVED & set(seqs):
        raise ConfigError(f"{where}: layout {name!r}: sequences must be distinct and not named "
                          f"{', '.join(sorted(DERIVED))}")
    chosen = entry.get("metric", "drift")
    if chosen in FREE_PRESETS:
        rows, extra, note, title = FREE_PRESETS[chosen]
    elif isinstance(chosen, str) and chosen in METRICS:
        rows, extra, note, title = _one_metric(chosen)
    else:
        raise ConfigError(f"{where}: layout {name!r}: metric must be one of {', '.join(FREE_PRESETS)} or a "
                          f"metric's key ({', '.join(METRICS)}), got {chosen!r}")
    title = entry.get("title") or title.format(", ".join(seqs))
    return Layout(str(name), str(title), tuple(seqs) + extra, rows, {q: q for q in seqs}, note=note, metric=chosen)
