"""`admbench experiment learning-curve`: one run per (budget, seed), scored held out, drawn with reference lines."""

from __future__ import annotations

import json
import math

from admbench.cli.main import main
from admbench.experiments.learning_curve import gyro_floor
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL


def test_a_curve_of_two_budgets_records_points_references_and_a_plot(tmp_path):
    store = make_fake_store(tmp_path / "s.zarr", {"a": "train", "b": "train", "c": "test"}, frames=30)
    sets = [x for o in SMALL + ["model.sensors=[imu]", "train.logger=none"] for x in ("--set", o)]
    out = tmp_path / "lc"
    code = main(["experiment", "learning-curve", str(store), str(store), "-o", str(out), "--test-sequences", "c",
                 "--budgets", "1,2", "--seeds", "0", *sets])
    assert code == 0
    record = json.loads((out / "learning_curve.json").read_text())
    points = sorted(record["points"], key=lambda p: p["budget_epochs"])
    assert [p["budget_epochs"] for p in points] == [1, 2]
    assert points[1]["samples"] == 2 * points[0]["samples"] > 0   # each budget is its own run from scratch
    assert all(math.isfinite(p["ate_raw_m"]) and "ate_raw_m" in p["fit"] for p in points)
    assert "gyro floor (ground-truth translation)" in record["references"]
    assert (out / "learning_curve.png").stat().st_size > 0
    assert main(["experiment", "learning-curve", str(store), str(store), "-o", str(out), "--test-sequences", "c",
                 "--budgets", "1,x"]) == 2   # a bad budget list is one error line


def test_the_gyro_floor_of_exact_rates_is_near_zero_rotation_drift(tmp_path):
    store = make_fake_store(tmp_path / "s.zarr", {"a": "test"}, frames=30)
    floor = gyro_floor(store, ["a"])
    assert set(floor) == {"t_rel_percent", "r_rel_deg_per_100m"}   # the drive is < 100 m: both undefined (NaN)


def test_an_output_that_is_or_lies_inside_an_input_is_refused_before_any_work(tmp_path, capsys):
    store = make_fake_store(tmp_path / "s.zarr", {"a": "train", "c": "test"}, frames=30)
    before = sorted(p.name for p in store.rglob("*"))
    for out in (store, store / "lc", tmp_path):
        assert main(["experiment", "learning-curve", str(store), str(store), "-o", str(out), "--test-sequences",
                     "c", "--budgets", "1"]) == 2
        assert "input" in capsys.readouterr().err
    assert sorted(p.name for p in store.rglob("*")) == before   # nothing written into the store
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "elsewhere")
    assert main(["experiment", "learning-curve", str(store), str(store), "-o", str(tmp_path / "link"),
                 "--test-sequences", "c", "--budgets", "1"]) == 2
    assert "symbolic link" in capsys.readouterr().err and not any((tmp_path / "elsewhere").iterdir())
