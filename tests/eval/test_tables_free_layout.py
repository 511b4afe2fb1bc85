"""A results spec's own tables (`layouts:`): any sequences, one metric each, rendered like the paper's."""

import csv
import shutil

import pytest

from admbench.cli.main import main


@pytest.fixture()
def spec_dir(tmp_path, real_fixtures):
    """Real KITTI 00 and its ORB-SLAM2 estimate under two names, 00 and 02, with a spec of two own tables."""
    kitti = real_fixtures / "evo_kitti00"
    for sub, name in (("poses", "KITTI_00_gt.txt"), ("orb", "KITTI_00_ORB.txt")):
        (tmp_path / sub).mkdir()
        for seq in ("00", "02"):
            shutil.copy(kitti / name, tmp_path / sub / f"{seq}.txt")
    (tmp_path / "spec.yaml").write_text(
        "spec_version: 1\ngt: poses\n"
        "layouts:\n"
        "  mine: {sequences: ['00', '02'], metric: drift, title: Drift on my sequences}\n"
        "  mine_ate: {sequences: ['02'], metric: ate}\n"
        "rows:\n"
        "  - {table: mine, method: ORB-SLAM2, config: VO, predictions: orb}\n"
        "  - {table: mine_ate, method: ORB-SLAM2, config: VO, predictions: orb}\n")
    return tmp_path


def test_own_tables_score_the_sequences_they_name(spec_dir):
    out = spec_dir / "tables"
    assert main(["eval", "--table", str(spec_dir / "spec.yaml"), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(f"{t}.{e}" for t in ("mine", "mine_ate")
                                                           for e in ("csv", "md", "tex"))
    rows = list(csv.DictReader((out / "mine.csv").open()))
    assert [r["source"] for r in rows] == ["measured"]          # no paper rows for a table of one's own
    r = rows[0]
    assert r["group"] == "Vision only"
    for col in ("00", "02", "overall", "pooled"):                # devkit on this real pair: 0.699734 %
        assert float(r[f"{col} t_rel (%)"]) == pytest.approx(0.699734, rel=1e-4), col
    md = (out / "mine.md").read_text()
    assert "Drift on my sequences" in md and "Reported rows" not in md
    ate = list(csv.DictReader((out / "mine_ate.csv").open()))
    assert [(r["aligned"], r["02 (m)"] == r["Avg. (m)"]) for r in ate] == [("0", True), ("1", True)], ate
    assert float(ate[1]["02 (m)"]) < float(ate[0]["02 (m)"])   # aligned below raw
    assert (out / "mine_ate.md").read_text().startswith("**ATE (m) on 02; \\* = SE(3)-aligned**")


@pytest.mark.parametrize("layout, message", [
    ("kitti_drift: {sequences: ['00']}", "not one of the paper's tables"),
    ("x: {sequences: []}", "non-empty list"),
    ("x: {sequences: ['00', '00']}", "distinct"),
    ("x: {sequences: ['00'], metric: speed}", "metric must be one of drift, ate, rpe"),
    ("x: {sequences: ['00'], colour: red}", "mapping of sequences, metric"),
])
def test_bad_own_tables_are_one_line(spec_dir, capsys, layout, message):
    (spec_dir / "bad.yaml").write_text(f"spec_version: 1\ngt: poses\nlayouts:\n  {layout}\nrows: []\n")
    capsys.readouterr()
    assert main(["eval", "--table", str(spec_dir / "bad.yaml"), "--out", str(spec_dir / "t")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "bad.yaml" in err[0], err
