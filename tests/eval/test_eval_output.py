"""Eval's terminal table never cuts a number or a header (80 columns, pipes), and results carry the run's name
so that evo_res compares runs."""

from __future__ import annotations

import json

import pytest

from admbench.cli.main import main
from admbench.eval import write_kitti
from admbench.eval.run_names import default_name, run_names
from admbench.predict.folder import PredictionSource
from tests.curves import curve

HEADERS = ("ATE raw (m)", "ATE se3 (m)", "RPE t (m)", "RPE r (deg)", "t_rel (%)", "r_rel (deg/100 m)", "segments")


@pytest.fixture
def runs(tmp_path):
    gt = tmp_path / "gt"
    for seq, n in (("05", 320), ("07", 180)):
        write_kitti(gt / f"{seq}.txt", curve(n))
        for run, seed in (("a", 1), ("b", 2)):
            write_kitti(tmp_path / run / "preds" / f"{seq}.txt", curve(n, seed=seed, noise=0.5 * seed))
    return tmp_path


def _numbers(doc: dict) -> list[str]:
    out = []
    for s in doc["sequences"].values():
        out += [f"{v:.4f}" for v in (s["ate_raw"]["rmse"], s["ate_aligned"]["rmse"], s["rpe"]["translation"]["rmse"],
                                     s["rpe"]["rotation"]["rmse"], s["kitti_drift"]["t_rel_percent"],
                                     s["kitti_drift"]["r_rel_deg_per_100m"])]
    return out


@pytest.mark.parametrize("columns", ["80", "60"])
def test_narrow_output_keeps_every_number_and_header(runs, capsys, monkeypatch, columns):
    monkeypatch.setenv("COLUMNS", columns)               # capsys: stdout is no terminal, as in a pipe
    js = runs / "r.json"
    assert main(["eval", str(runs / "a" / "preds"), "--gt", str(runs / "gt"), "--json", str(js)]) == 0
    text = capsys.readouterr().out
    table = [line for line in text.splitlines() if not line.startswith("wrote ")]
    assert "…" not in text and max(len(line) for line in table) <= int(columns)
    for value in _numbers(json.loads(js.read_text())):
        assert value in text
    for head in HEADERS:
        assert head in text
    assert "sequence 05" in text and "sequence 07" in text and "sequence pooled" in text


def test_wide_terminal_keeps_one_table(runs, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    assert main(["eval", str(runs / "a" / "preds"), "--gt", str(runs / "gt")]) == 0
    text = capsys.readouterr().out
    assert any(all(h in line for h in HEADERS) for line in text.splitlines())   # one header line
    assert "one block per" not in text


def test_several_runs_at_80_columns_keep_mean_std_n(runs, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    js = runs / "m.json"
    assert main(["eval", str(runs / "a" / "preds"), str(runs / "b" / "preds"), "--gt", str(runs / "gt"), "--runs",
                 "--json", str(js)]) == 0
    text = capsys.readouterr().out
    agg = json.loads(js.read_text())["aggregate"]["sequences"]["05"]["ate_raw_rmse_m"]
    assert f"{agg['mean']:.4f} ± {agg['std']:.4f} (2)" in text and "…" not in text


def test_named_results_load_in_evo_and_pass_evo_res_uniqueness(runs, capsys):
    from evo.tools import file_interface, pandas_bridge

    for run in ("a", "b"):
        assert main(["eval", str(runs / run / "preds"), "--gt", str(runs / "gt"), "--name", run,
                     "--save-results", str(runs / "results" / run)]) == 0
    assert "wrote 8 evo result zips" in capsys.readouterr().out
    files = [str(runs / "results" / run / "05" / "ape_raw.zip") for run in ("a", "b")]
    assert [file_interface.load_res_file(f).info["est_name"] for f in files] == ["a", "b"]
    keys = pandas_bridge.load_results_as_dataframe(files, False, False).columns.values.tolist()
    assert sorted(keys) == ["a", "b"]                      # evo_res refuses repeated names


def test_default_name_is_the_run_of_the_checkpoint(tmp_path):
    def source(label, checkpoint=None, degrade=(), seed=None):
        record = None if checkpoint is None else {"checkpoint": checkpoint, "sequences": [],
                                                  "request": {"degrade": list(degrade)}}
        return PredictionSource(label, tmp_path / label, tmp_path / label, record, None, seed)

    assert default_name(source("preds", "/r/lio/checkpoints/epoch_0002.pt")) == "lio"
    assert default_name(source("seed-1", "/r/lio/seed-1/checkpoints/best.pt", seed=1)) == "lio/seed-1"
    assert default_name(source("p", "/r/lio/checkpoints/e.pt", ["imu=noise:2"])) == "lio (imu=noise:2)"
    assert default_name(source("kiss")) == "kiss"           # no record: the folder's name
    twins = [source("preds", "/r/lio/checkpoints/e.pt"), source("preds-2", "/q/lio/checkpoints/e.pt")]
    assert run_names(twins) == {"preds": "lio", "preds-2": "lio-2"}
    assert run_names(twins, ["x", "y"]) == {"preds": "x", "preds-2": "y"}
    with pytest.raises(Exception, match="one name per run"):
        run_names(twins, ["x", "y", "z"])
