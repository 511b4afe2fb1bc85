"""The metric registry (`admbench.eval.metrics`) is the one home of what is reported: a metric added there (one
entry and its function) shows in a results spec's table, the multi-run aggregate, the terminal table and the
validation summary without any other edit; and the summaries pool each metric as documented."""

from __future__ import annotations

import csv
import math
import shutil

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.eval import evaluate, metrics
from admbench.eval.multi_run import aggregate_results, pooled_values

#: A metric no output knew of: the largest raw position error of a sequence.
FAKE = metrics.Metric("ate_raw_max_m", "ate_raw_max_m", "ATE max", "m", lambda s: s.ate_raw["max"], metrics.MEAN,
                      table_label="ATE max", decimals=3)


@pytest.fixture()
def fake_metric(monkeypatch):
    monkeypatch.setitem(metrics.METRICS, FAKE.key, FAKE)
    return FAKE


@pytest.fixture()
def kitti_pair(tmp_path, real_fixtures):
    """Real KITTI 00 and its ORB-SLAM2 estimate as sequences 00 and 02."""
    kitti = real_fixtures / "evo_kitti00"
    for sub, name in (("poses", "KITTI_00_gt.txt"), ("orb", "KITTI_00_ORB.txt")):
        (tmp_path / sub).mkdir()
        for seq in ("00", "02"):
            shutil.copy(kitti / name, tmp_path / sub / f"{seq}.txt")
    return tmp_path


def _result(kitti_pair):
    from admbench.eval import load_ground_truth, load_predictions

    return evaluate(load_predictions(kitti_pair / "orb", ["00", "02"]), load_ground_truth(kitti_pair / "poses"))


def test_an_added_metric_is_a_table_column(fake_metric, kitti_pair):
    (kitti_pair / "spec.yaml").write_text(
        "spec_version: 1\ngt: poses\n"
        "layouts:\n  worst: {sequences: ['00', '02'], metric: ate_raw_max_m}\n"
        "rows:\n  - {table: worst, method: ORB-SLAM2, config: VO, predictions: orb}\n")
    out = kitti_pair / "tables"
    assert main(["eval", "--table", str(kitti_pair / "spec.yaml"), "--out", str(out)]) == 0
    expected = _result(kitti_pair).sequences["00"].ate_raw["max"]
    row, = csv.DictReader((out / "worst.csv").open())
    assert [k for k in row if k.endswith("(m)")] == ["00 (m)", "02 (m)", "Avg. (m)"]
    assert float(row["00 (m)"]) == float(row["Avg. (m)"]) == pytest.approx(expected)
    md = (out / "worst.md").read_text()
    assert md.startswith("**ATE max (m) on 00, 02**") and f"{expected:.3f}" in md   # its own decimals


def test_an_added_metric_is_in_the_summaries(fake_metric, kitti_pair, capsys):
    res = _result(kitti_pair)
    worst = res.sequences["00"].ate_raw["max"]
    assert metrics.validation_summary(res)["ate_raw_max_m"] == pytest.approx(worst)
    assert pooled_values(res)["ate_raw_max_m"] == pytest.approx(worst)
    agg = aggregate_results({"a": res, "b": res})
    assert agg["sequences"]["02"]["ate_raw_max_m"]["mean"] == pytest.approx(worst)
    assert agg["pooled"]["ate_raw_max_m"]["n"] == 2
    assert main(["eval", str(kitti_pair / "orb"), "--gt", str(kitti_pair / "poses"), "--sequences", "00"]) == 0
    assert f"{worst:.4f}" in capsys.readouterr().out


def test_summaries_pool_drift_by_segments_and_ate_by_the_plain_mean(kitti_pair):
    res = _result(kitti_pair)
    heldout = metrics.summary(res, metrics.HELDOUT_SUMMARY)
    assert list(heldout) == ["t_rel_percent", "r_rel_deg_per_100m", "drift_segments", "ate_raw_m", "ate_aligned_m"]
    assert heldout["t_rel_percent"] == res.pooled_drift.t_rel_percent
    assert heldout["drift_segments"] == sum(s.drift.count for s in res.sequences.values())
    assert heldout["ate_raw_m"] == float(np.mean([s.ate_raw["rmse"] for s in res.sequences.values()]))
    # the eval JSON's pooled ATE is the RMSE over every frame instead (equal here: the two sequences are one)
    assert res.to_dict()["pooled"]["ate_raw_rmse_m"] == pytest.approx(heldout["ate_raw_m"])


def test_validation_keeps_a_nan_that_the_other_summaries_skip(kitti_pair):
    res = _result(kitti_pair)
    res.sequences["02"].ate_raw = {**res.sequences["02"].ate_raw, "rmse": math.nan}
    assert math.isnan(metrics.validation_summary(res)["ate_raw_m"])
    assert metrics.summary(res, ["ate_raw_m"])["ate_raw_m"] == res.sequences["00"].ate_raw["rmse"]


def test_an_unknown_metric_is_refused_naming_the_known_ones():
    with pytest.raises(KeyError, match="t_rel_percent"):
        metrics.metric("speed")
