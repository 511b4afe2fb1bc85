"""Building the tables of a results spec: every measured row evaluated (each of its runs), next to the paper's
reported rows, in the paper's order."""

from __future__ import annotations

from admbench.eval.evaluate import evaluate
from admbench.eval.tables.layouts import LAYOUTS
from admbench.eval.tables.rows import Table, combine_runs, measured_rows, reported_rows
from admbench.eval.tables.spec import column_sequences, spec_layouts
from admbench.eval.trajectory_io import load_ground_truth, load_predictions


def row_sources(row: dict) -> list:
    """The runs of a spec row's `predictions` (one folder, a seed set, or a list of folders)."""
    from admbench.predict.folder import resolve_sources

    preds = row["predictions"]
    return resolve_sources(preds if isinstance(preds, list) else [preds])


def build_tables(spec: dict, include_reported: bool = True) -> tuple[list[Table], dict]:
    """Evaluate every measured row of the spec and assemble the tables it touches (in paper order).

    Returns the tables and, per measured row (and run), its predictions, ground truth and the dataset of
    each sequence where recorded (for plots).
    """
    from admbench.eval.plot_plane import record_datasets, store_dataset
    from admbench.predict.folder import check_pose_counts

    layouts = spec_layouts(spec)
    kinds = [k for k in layouts if any(r["table"] == k for r in spec["rows"])] or list(spec.get("tables", []))
    tables = {k: Table(layouts[k], reported_rows(k) if include_reported and k in LAYOUTS else []) for k in kinds}
    gt_cache: dict[str, dict] = {}
    loaded = {}
    for row in spec["rows"]:
        layout = layouts[row["table"]]
        names = sorted(set(sum(column_sequences(layout, row).values(), [])))
        gt_all = gt_cache.setdefault(row["gt"], load_ground_truth(row["gt"]))
        sources = row_sources(row)
        per_run = []
        for source in sources:
            pred = load_predictions(source.trajectories, names)
            check_pose_counts(source, pred)
            result = evaluate(pred, {n: gt_all[n] for n in names if n in gt_all}, align="se3")
            per_run.append(measured_rows(layout, row, result))
            name = f"{row['method']} ({row.get('config') or row.get('group', '')})"
            gt_dataset = store_dataset(row["gt"])
            datasets = {**(dict.fromkeys(names, gt_dataset) if gt_dataset else {}), **record_datasets(source.record)}
            loaded[name if len(sources) == 1 else f"{name} {source.label}"] = (pred, gt_all, datasets)
        tables[row["table"]].rows.extend(combine_runs(per_run, any(s.seed is not None for s in sources)))
    for table in tables.values():
        order = list(dict.fromkeys(r.group for r in table.rows))
        table.rows.sort(key=lambda r: order.index(r.group))      # stable: reported first within a group
    return list(tables.values()), loaded
