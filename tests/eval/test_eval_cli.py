"""`admbench eval` end to end: results JSON, bad inputs (one message naming file + line, nothing written),
the paper's tables from a results spec, and plots."""

import json
import math
import shutil

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.eval import write_kitti
from tests.curves import curve as _curve


@pytest.fixture
def folders(tmp_path):
    gt, pred = tmp_path / "poses", tmp_path / "pred"
    for seq, n in (("05", 300), ("07", 150)):
        write_kitti(gt / f"{seq}.txt", _curve(n))
        write_kitti(pred / f"{seq}.txt", _curve(n, seed=1, noise=0.05))
    return gt, pred


def test_results_json_per_sequence_and_pooled(folders, tmp_path, capsys):
    gt, pred = folders
    out = tmp_path / "res.json"
    assert main(["eval", str(pred), "--gt", str(gt), "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert set(res["sequences"]) == {"05", "07"}
    assert res["units"]["t_rel"] == "%" and res["units"]["r_rel"] == "deg/100m"
    assert res["params"]["kitti_drift"]["lengths_m"] == [100.0 * k for k in range(1, 9)]
    assert res["params"]["kitti_drift"]["step_frames"] == 10
    n05 = res["sequences"]["05"]["kitti_drift"]["segments"]
    n07 = res["sequences"]["07"]["kitti_drift"]["segments"]
    assert n05 > 0 and n07 > 0 and res["pooled"]["kitti_drift"]["segments"] == n05 + n07
    assert res["sequences"]["05"]["ate_aligned"]["rmse"] <= res["sequences"]["05"]["ate_raw"]["rmse"]
    assert "05" in capsys.readouterr().out


def _corrupt(path, lineno, text):
    lines = path.read_text().splitlines()
    lines[lineno - 1] = text
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("case", ["11 numbers", "13 numbers", "nan", "rotation", "length", "missing"])
def test_bad_input_one_message_no_output(folders, tmp_path, capsys, case):
    gt, pred = folders
    target = pred / "07.txt"
    expect = {"11 numbers": "line 9: 11 numbers, expected 12", "13 numbers": "line 9: 13 numbers, expected 12",
              "nan": "line 9: NaN", "rotation": "line 9: rotation is not orthonormal",
              "length": "line 150: prediction has 149 poses", "missing": "missing prediction for sequence 07"}[case]
    good = "1 0 0 0 0 1 0 0 0 0 1 0"
    if case == "11 numbers":
        _corrupt(target, 9, good[:-2])
    elif case == "13 numbers":
        _corrupt(target, 9, good + " 1")
    elif case == "nan":
        _corrupt(target, 9, good.replace("0 0 0 1 0", "0 0 0 1 nan", 1))
    elif case == "rotation":
        _corrupt(target, 9, "1 0 0 0 0 1 0 0 0 0.5 1 0")
    elif case == "length":
        target.write_text("\n".join(target.read_text().splitlines()[:-1]) + "\n")
    else:
        target.unlink()
    out = tmp_path / "res.json"
    plots = tmp_path / "plots"
    assert main(["eval", str(pred), "--gt", str(gt), "--sequences", "05,07", "--json", str(out),
                 "--plot", str(plots)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(target) in err[0] and expect in err[0], err
    assert not out.exists() and not plots.exists()
    assert not list(tmp_path.glob(".res.json*"))


def test_plots_written(folders, tmp_path):
    gt, pred = folders
    assert main(["eval", str(pred), "--gt", str(gt), "--plot", str(tmp_path / "plots")]) == 0
    pngs = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert pngs == ["drift_by_length.png", "trajectory_05.png", "trajectory_07.png",
                    f"trajectory_error_{pred.name}_05.png", f"trajectory_error_{pred.name}_07.png"]
    assert all((tmp_path / "plots" / p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)


def test_tables_from_spec_reported_next_to_measured(tmp_path, real_fixtures):
    kitti = real_fixtures / "evo_kitti00"
    gt, pred = tmp_path / "poses", tmp_path / "orb"
    for seq in ("05", "07", "10"):                  # the same real pair under each name: known expected values
        (gt).mkdir(exist_ok=True)
        pred.mkdir(exist_ok=True)
        shutil.copy(kitti / "KITTI_00_gt.txt", gt / f"{seq}.txt")
        shutil.copy(kitti / "KITTI_00_ORB.txt", pred / f"{seq}.txt")
    spec = tmp_path / "spec.yaml"
    spec.write_text("spec_version: 1\ngt: poses\nrows:\n"
                    "  - {table: kitti_drift, method: ORB-SLAM2, config: VIO, predictions: orb}\n")
    out = tmp_path / "tables"
    assert main(["eval", "--table", str(spec), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["kitti_drift.csv", "kitti_drift.md", "kitti_drift.tex"]
    csv_rows = [line.split(",") for line in (out / "kitti_drift.csv").read_text().splitlines()]
    header, body = csv_rows[0], csv_rows[1:]
    measured = [r for r in body if r[5] == "measured"]
    reported = [r for r in body if r[5] == "reported"]
    assert len(reported) == 10 and len(measured) == 1
    m = dict(zip(header, measured[0]))
    assert m["group"] == "Vision–IMU"
    # devkit reference for this pair: t_rel 0.699734 %, r_rel 0.253352 deg/100 m; pooling three copies keeps it
    assert float(m["overall t_rel (%)"]) == pytest.approx(0.699734, rel=1e-4)
    assert float(m["10 r (deg/100 m)"]) == pytest.approx(0.253352, rel=1e-4)
    tex = (out / "kitti_drift.tex").read_text()
    assert r"\toprule" in tex and r"\bottomrule" in tex and r"\textbf{0.70}" in tex   # best in its group
    md = (out / "kitti_drift.md").read_text()
    assert "| ORB-SLAM2 | measured | **0.70** | **0.25** |" in md and "mean over all segments" in md
    assert "Reported rows as printed in the paper" in md
    assert main(["eval", "--table", str(spec), "--out", str(tmp_path / "alone"), "--no-reported"]) == 0
    for name in ("kitti_drift.md", "kitti_drift.tex"):   # no paper rows shown, none spoken of
        text = (tmp_path / "alone" / name).read_text()
        assert "Reported rows" not in text and "mean over all segments" in text, name


def test_spec_errors_are_clear(tmp_path, capsys):
    spec = tmp_path / "spec.yaml"
    spec.write_text("spec_version: 1\nrows:\n  - {table: nonsense, method: X, predictions: p, gt: g}\n")
    assert main(["eval", "--table", str(spec)]) == 2
    assert "unknown table 'nonsense'" in capsys.readouterr().err
    spec.write_text("spec_version: 1\nrows:\n  - {table: carla_ate, method: X, config: VIO, predictions: p, gt: g}\n")
    assert main(["eval", "--table", str(spec)]) == 2
    assert "ground truth not found" in capsys.readouterr().err
    # a column the table does not have is refused, naming the row by its method and the table's columns
    spec.write_text("spec_version: 1\nrows:\n  - {table: kitti_drift, method: Mine, config: VO, predictions: p, "
                    "gt: g, sequences: {'00': '00'}}\n")
    assert main(["eval", "--table", str(spec)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "rows[1] (method 'Mine')" in err[0] and "no column '00'" in err[0], err
    assert "its columns: 05, 07, 10" in err[0], err


def test_carla_ate_table_measured_raw_and_aligned(tmp_path):
    gt, pred = tmp_path / "gt", tmp_path / "pred"
    for k, cond in enumerate(("ClearNoon", "FoggyNoon", "RainyNight")):
        for dyn in ("static", "dynamic"):
            write_kitti(gt / "Town05" / cond / f"{dyn}.txt", _curve(60))
            write_kitti(pred / "Town05" / cond / f"{dyn}.txt", _curve(60, seed=k, noise=0.1))
    spec = tmp_path / "spec.yaml"
    spec.write_text("spec_version: 1\ngt: gt\nrows:\n"
                    "  - {table: carla_ate, method: Ours, config: LVIO, predictions: pred}\n"
                    "  - {table: rpe, method: Ours, config: RLVIO, predictions: pred}\n")
    out = tmp_path / "t"
    assert main(["eval", "--table", str(spec), "--out", str(out), "--format", "csv"]) == 0
    rows = [line.split(",") for line in (out / "carla_ate.csv").read_text().splitlines()]
    ours = [dict(zip(rows[0], r)) for r in rows[1:] if r[2] == "Ours"]
    assert [r["aligned"] for r in ours] == ["0", "1"]
    vals = [float(ours[1][c]) for c in rows[0][6:12]]
    assert float(ours[1]["Avg. (m)"]) == pytest.approx(np.mean(vals))
    assert all(float(ours[1][c]) <= float(ours[0][c]) + 1e-12 for c in rows[0][6:13])
    vins = next(dict(zip(rows[0], r)) for r in rows[1:] if r[2] == "VINS-SVIO")
    assert vins["FN(S) (m)"] == "fail" and vins["Avg. (m)"] == ""
    rpe = [line.split(",") for line in (out / "rpe.csv").read_text().splitlines()]
    (measured,) = [dict(zip(rpe[0], r)) for r in rpe[1:] if r[5] == "measured"]   # one row: RPE_t and RPE_r
    assert measured["method"] == "Ours" and measured["metric"] == ""
    assert rpe[0][6:8] == ["CN(S) RPE_t (mm)", "CN(S) RPE_r (deg)"]                 # units in the headers
    assert not math.isnan(float(measured["Avg. RPE_t (mm)"])) and not math.isnan(float(measured["Avg. RPE_r (deg)"]))
    assert [h.split()[0] for h in rpe[0][6::2]] == [h.split()[0] for h in rows[0][6:13]]   # same column order


def test_a_ground_truth_file_of_another_stem_is_named_with_the_rule(tmp_path, capsys):
    pred, gt = tmp_path / "pred", tmp_path / "gt"
    write_kitti(pred / "00.txt", _curve(30, noise=0.01))
    write_kitti(gt / "gt00_tum.txt", _curve(30))
    assert main(["eval", str(pred), "--gt", str(gt)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no ground truth for sequence '00'" in err[0], err
    assert "it holds gt00_tum" in err[0] and "matched by its stem: 00.txt" in err[0], err
