"""Reading a results spec (`results_spec.yaml`): its own layouts and its measured rows, every field checked
and every path resolved against the spec's folder, so that building the tables needs no further checks."""

from __future__ import annotations

from pathlib import Path

from admbench.errors import ConfigError
from admbench.eval.tables.layouts import LAYOUTS, Layout, free_layout
from admbench.sensor_sets import LABELS
from admbench.yaml_io import load_yaml

SPEC_VERSION = 1
CONFIG_GROUPS = LABELS   # a row's config -> its group (`admbench.sensor_sets`, shared with the model)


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
                not all(isinstance(row.get(k, ""), str) for k in ("table", "method", "config", "group", "gt", "data")):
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
            from admbench.output_paths import name_problem

            for value in chosen.values():   # each becomes a file name (SEQ.txt): checked here, naming the spec
                for name in ([value] if isinstance(value, str) else value):
                    why = name_problem(name)
                    if why:
                        raise ConfigError(f"{where}: sequence name {why}")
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


def column_sequences(layout: Layout, row: dict) -> dict[str, list[str]]:
    """Each column's sequence names for a row: the layout's defaults, replaced by the row's `sequences:`."""
    cols = {c: s for c, s in layout.sequences.items()}
    cols.update(row.get("sequences") or {})
    return {c: ([s] if isinstance(s, str) else list(s)) for c, s in cols.items()}
