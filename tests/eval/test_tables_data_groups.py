"""Rows measured on other data than the paper's (`data:` in a results spec) never share a group, nor a bold, with the
paper's rows; a column with one value in its group is not bold (nothing was compared)."""

import csv

import numpy as np

from admbench.cli.main import main
from admbench.eval import write_kitti
from admbench.geometry.se3 import euler_to_matrix, make_pose


def _drive(n: int, scale: float = 1.0) -> np.ndarray:
    yaw = np.cumsum(np.full(n, 0.004))
    rot = euler_to_matrix(np.stack([np.zeros(n), yaw, np.zeros(n)], 1))
    return make_pose(rot, scale * np.cumsum(np.stack([np.sin(yaw), np.zeros(n), np.cos(yaw)], 1), axis=0))


def test_synthetic_rows_form_their_own_groups(tmp_path):
    for seq in ("05", "07", "10"):
        write_kitti(tmp_path / "gt" / f"{seq}.txt", _drive(300))
        write_kitti(tmp_path / "a" / f"{seq}.txt", _drive(300, 1.001))   # far better than any paper row
        write_kitti(tmp_path / "b" / f"{seq}.txt", _drive(300, 1.02))
    cols = "{'05': '05', '07': '07', '10': '10'}"
    (tmp_path / "spec.yaml").write_text(
        "spec_version: 1\ngt: gt\nrows:\n"
        f"  - {{table: kitti_drift, method: A, config: LIO, data: synthetic, predictions: a, sequences: {cols}}}\n"
        f"  - {{table: kitti_drift, method: B, config: LIO, data: synthetic, predictions: b, sequences: {cols}}}\n"
        f"  - {{table: kitti_drift, method: C, group: Baselines, data: synthetic, predictions: b, "
        f"sequences: {cols}}}\n")
    assert main(["eval", "--table", str(tmp_path / "spec.yaml"), "--out", str(tmp_path / "t")]) == 0
    rows = list(csv.DictReader((tmp_path / "t" / "kitti_drift.csv").open()))
    ours = [r for r in rows if r["source"] == "measured, synthetic"]
    assert [r["method"] for r in ours] == ["A", "B", "C"]
    assert {r["group"] for r in ours} == {"LiDAR–IMU (synthetic data)", "Baselines (synthetic data)"}
    assert not {r["group"] for r in ours} & {r["group"] for r in rows if r["source"] == "reported"}
    md = (tmp_path / "t" / "kitti_drift.md").read_text()
    line = {r.split("|")[1].strip(): r.split("|") for r in md.splitlines() if r.startswith("| ")}
    assert "**" in line["A"][3] and "**" not in line["B"][3]    # A has the best t_rel of its own group
    assert "**" not in line["C"]                                # a group of one: nothing to compare
    reported = [r.split("|") for r in md.splitlines() if "| reported |" in r]
    assert any("**" in r[3] for r in reported)                  # the paper's groups keep their own bold
    assert "measured on synthetic data, not on the data the caption names" in md
    assert "measured on synthetic data" in (tmp_path / "t" / "kitti_drift.tex").read_text()


def test_a_bad_sequence_name_in_a_spec_names_the_spec_and_row(tmp_path, capsys):
    (tmp_path / "p").mkdir()
    (tmp_path / "spec.yaml").write_text("spec_version: 1\ngt: p\nrows:\n  - {table: kitti_drift, method: M, "
                                        "config: LIO, predictions: p, sequences: {'05': '-1e39'}}\n")
    assert main(["eval", "--table", str(tmp_path / "spec.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "spec.yaml: rows[1] (method 'M'): sequence name '-1e39'" in err[0], err
