"""Tables I and V: measured 'overall' is the plain mean of the row's own per-sequence cells (the paper's
definition), and the devkit's pooled mean sits in its own labelled 'pooled' column."""

import csv

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.eval import write_kitti
from admbench.eval.kitti_drift import kitti_drift, pool
from admbench.eval.trajectory_io import load_ground_truth, load_predictions
from admbench.geometry.se3 import euler_to_matrix, make_pose


def _drive(n: int, yaw_rate: float, scale: float = 1.0) -> np.ndarray:
    """A 1 m/frame curve; ``scale`` != 1 stretches the path (a translation drift of |scale - 1|)."""
    yaw = np.cumsum(np.full(n, yaw_rate))
    rot = euler_to_matrix(np.stack([np.zeros(n), yaw, np.zeros(n)], 1))
    pos = scale * np.cumsum(np.stack([np.sin(yaw), np.zeros(n), np.cos(yaw)], 1), axis=0)
    return make_pose(rot, pos)


def _measured(path) -> dict:
    rows = list(csv.DictReader(path.open()))
    (row,) = [r for r in rows if r["source"] == "measured"]
    return row


@pytest.mark.parametrize("table, columns", [("kitti_drift", {"05": "05", "07": "07", "10": "10"}),
                                            ("ablation", {"static": "05", "dynamic": "07"})])
def test_overall_is_plain_mean_and_pooled_is_labelled(tmp_path, table, columns):
    gt, pred = tmp_path / "gt", tmp_path / "pred"
    # different lengths and errors: the segment-pooled mean weights the long sequence more than the plain mean
    for seq, n, scale in (("05", 700, 1.01), ("07", 250, 1.06), ("10", 400, 1.03)):
        write_kitti(gt / f"{seq}.txt", _drive(n, 0.004))
        write_kitti(pred / f"{seq}.txt", _drive(n, 0.004, scale))
    spec = tmp_path / "spec.yaml"
    config = "" if table == "ablation" else ", config: LIO"
    spec.write_text(f"spec_version: 1\ngt: gt\nrows:\n  - {{table: {table}, method: M{config}, group: G, "
                    f"predictions: pred, sequences: {columns}}}\n")
    assert main(["eval", "--table", str(spec), "--out", str(tmp_path / "t")]) == 0
    m = _measured(tmp_path / "t" / f"{table}.csv")
    for q in ("t_rel (%)", "r (deg/100 m)"):
        cells = [float(m[f"{c} {q}"]) for c in columns]
        assert float(m[f"overall {q}"]) == pytest.approx(np.mean(cells), rel=1e-9)
    truth, est = load_ground_truth(gt), load_predictions(pred, list(columns.values()))
    pooled = pool([kitti_drift(truth[s].poses, est[s].poses) for s in columns.values()])
    assert float(m["pooled t_rel (%)"]) == pytest.approx(pooled.t_rel_percent, rel=1e-9)
    assert abs(float(m["pooled t_rel (%)"]) - float(m["overall t_rel (%)"])) > 0.1   # the two really differ
    rows = list(csv.DictReader((tmp_path / "t" / f"{table}.csv").open()))
    assert all(r["pooled t_rel (%)"] == "" for r in rows if r["source"] == "reported")   # the paper prints none
    md = (tmp_path / "t" / f"{table}.md").read_text()
    assert "plain mean" in md and "'pooled'" in md


def test_reported_overall_is_the_plain_mean_in_the_paper():
    """The definition matches the paper: LIO-SAM (1.69 + 2.87 + 4.97) / 3 = 3.18 in Table I."""
    from admbench.eval.tables import reported_numbers

    for r in reported_numbers()["kitti_drift"]["rows"]:
        v = r["values"]
        seqs = [v[c][0] for c in ("05", "07", "10") if isinstance(v[c], list) and v[c][0] is not None]
        if len(seqs) == 3 and isinstance(v["overall"], list) and v["overall"][0] is not None:
            assert v["overall"][0] == pytest.approx(np.mean(seqs), abs=0.011), r["method"]


def test_every_table_v_row_maps_to_a_config_that_builds():
    from admbench.config import load_config, load_sections
    from admbench.eval.tables import ABLATION_OVERRIDES, reported_numbers
    from admbench.models.build import model_from_config

    rows = {(r["group"], r["method"]) for r in reported_numbers()["ablation"]["rows"]}
    assert rows == set(ABLATION_OVERRIDES)
    for key, overrides in ABLATION_OVERRIDES.items():
        model, loss = model_from_config(load_sections("tiny", ["model.sensors=LIO"] + overrides))
        for item in overrides:                       # the built model really carries each override
            section, rest = item.split(".", 1)
            name, value = rest.split("=")
            if section == "model":
                assert str(getattr(model.config, name)).lower() == value, (key, item)
            else:
                assert (loss.lambda_bal > 0) == (value == "true"), (key, item)
    hybrid = load_config("tiny", ABLATION_OVERRIDES[("ASMoE Router", "NN w Attention")])["model"]
    assert (hybrid["router_translation"], hybrid["router_rotation"]) == ("nn", "attention")
