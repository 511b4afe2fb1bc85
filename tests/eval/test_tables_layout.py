"""Table layouts: baselines in their own group, RPE as one row per method with units in the headers, and the
CARLA-Loc tables' columns in one order."""

from __future__ import annotations

import csv

from admbench.cli.main import main
from admbench.eval import write_kitti
from admbench.eval.tables import LAYOUTS
from tests.curves import curve

CONDITIONS = ("ClearNoon", "FoggyNoon", "RainyNight")


def _groups(md: str) -> list[tuple[str, list[str]]]:
    """(group, its row labels) in the order the Markdown table prints them."""
    out: list[tuple[str, list[str]]] = []
    for line in md.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if line.startswith("| **") and all(c == "" for c in cells[1:]):
            out.append((cells[0].strip("*"), []))
        elif line.startswith("| ") and out:
            out[-1][1].append(cells[0])
    return out


def test_baselines_get_their_own_group(tmp_path):
    gt, model, cv = tmp_path / "gt", tmp_path / "model", tmp_path / "cv"
    for seq in ("05", "07", "10"):
        write_kitti(gt / f"{seq}.txt", curve(300))
        write_kitti(model / f"{seq}.txt", curve(300, seed=1, noise=0.05))
        write_kitti(cv / f"{seq}.txt", curve(300, seed=2, noise=0.3))
    spec = tmp_path / "spec.yaml"
    spec.write_text("spec_version: 1\ngt: gt\nrows:\n"
                    "  - {table: kitti_drift, method: Model, config: LVIO, predictions: model}\n"
                    "  - {table: kitti_drift, method: constant velocity, group: Baselines, predictions: cv}\n")
    out = tmp_path / "t"
    assert main(["eval", "--table", str(spec), "--out", str(out)]) == 0
    groups = dict(_groups((out / "kitti_drift.md").read_text()))
    assert "constant velocity" in groups["Baselines"]
    assert "Model" in groups["LiDAR–Vision–IMU"] and "constant velocity" not in groups["LiDAR–Vision–IMU"]
    rows = {r["method"]: r for r in csv.DictReader((out / "kitti_drift.csv").open())}
    assert rows["constant velocity"]["group"] == "Baselines"


def test_rpe_is_one_row_per_method_with_units_and_carla_column_order(tmp_path):
    gt, pred = tmp_path / "gt", tmp_path / "pred"
    for k, cond in enumerate(CONDITIONS):
        for dyn in ("static", "dynamic"):
            write_kitti(gt / "Town05" / cond / f"{dyn}.txt", curve(60))
            write_kitti(pred / "Town05" / cond / f"{dyn}.txt", curve(60, seed=k, noise=0.1))
    spec = tmp_path / "spec.yaml"
    spec.write_text("spec_version: 1\ngt: gt\nrows:\n"
                    "  - {table: rpe, method: Ours, config: RLVIO, predictions: pred}\n"
                    "  - {table: carla_ate, method: Ours, config: RLVIO, predictions: pred}\n")
    out = tmp_path / "t"
    assert main(["eval", "--table", str(spec), "--out", str(out)]) == 0
    md = (out / "rpe.md").read_text()
    head = next(line for line in md.splitlines() if line.startswith("| Method"))
    assert "CN(S) RPE\\_t (mm)" in head and "CN(S) RPE\\_r (deg)" in head and "Avg. RPE\\_t (mm)" in head
    labels = [label for _, rows in _groups(md) for label in rows]
    assert "Ours" in labels and not any("rpe" in label for label in labels)
    assert labels.count("ADM-Fusion") == 2                    # the paper's LVIO and RLVIO rows, one each
    tex = (out / "rpe.tex").read_text()
    assert r"RPE$_t$ (mm) & RPE$_r$ (deg)" in tex
    assert LAYOUTS["rpe"].columns == LAYOUTS["carla_ate"].columns
    rpe_cols = [h.split()[0] for h in next(csv.reader((out / "rpe.csv").open()))[6::2]]
    ate_cols = [h.split()[0] for h in next(csv.reader((out / "carla_ate.csv").open()))[6:]]
    assert rpe_cols == ate_cols
    reported = next(r for r in csv.DictReader((out / "rpe.csv").open()) if r["group"] == "LVIO")
    assert float(reported["CN(S) RPE_t (mm)"]) == 20.53 and float(reported["CN(S) RPE_r (deg)"]) == 0.025
    assert "| 20.53 | 0.025 |" in md                          # RPE_r keeps three decimals
