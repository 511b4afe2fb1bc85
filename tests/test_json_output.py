"""Every JSON file admbench writes is strict JSON: a missing value is `null`, never a bare NaN or Infinity."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from admbench import json_io
from admbench.cli.main import main
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL

FAST = SMALL + ["train.logger=none", "model.sensors=[imu]"]


def _refuse(name: str):
    raise ValueError(f"bare {name} in JSON")


def strict_load(text: str):
    """`json.loads` that refuses NaN, Infinity and -Infinity, as strict parsers do."""
    return json.loads(text, parse_constant=_refuse)


def test_helper_turns_every_non_finite_float_into_null():
    obj = {"a": math.nan, "b": [math.inf, -math.inf, 1.5], "c": (np.float32("nan"), np.float64(2.0)),
           "d": {"e": np.array([1.0, np.nan])}, "f": np.int64(3), "g": np.bool_(True), "h": "NaN", "i": None}
    text = json_io.dumps(obj)
    assert strict_load(text) == {"a": None, "b": [None, None, 1.5], "c": [None, 2.0], "d": {"e": [1.0, None]},
                                 "f": 3, "g": True, "h": "NaN", "i": None}
    assert json_io.finite_json(obj)["b"][2] == 1.5 and obj["a"] != obj["a"]  # the input is not changed
    with pytest.raises(ValueError):
        strict_load(json.dumps({"a": math.nan}))   # what plain json.dumps writes is refused by the strict parse


def _train(store: Path, out: Path, *extra: str) -> None:
    args = ["train", "tiny", "--store", str(store), "--out", str(out), "--quiet"]
    for item in FAST:
        args += ["--set", item]
    assert main(args + list(extra)) == 0


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    """A seed set (1 seed, 2 epochs), a run fine-tuned from it, their predictions and evaluations."""
    base = tmp_path_factory.mktemp("json")
    store = make_fake_store(base / "fake.zarr", frames=24)   # 24 frames: under 100 m, so t_rel has no segment
    _train(store, base / "set", "--seeds", "0", "--epochs", "2")
    _train(store, base / "ft", "--epochs", "1", "--init-from", str(base / "set" / "seed-0"))
    for run, pred in (("set", "pred_set"), ("ft", "pred_ft")):
        assert main(["predict", str(base / run), str(store), str(base / pred), "--no-plots", "--device", "cpu"]) == 0
        assert main(["eval", str(base / pred), "--json", str(base / f"{pred}.json")]) == 0
    return base


def test_every_json_file_of_a_training_prediction_and_eval_is_strict(outputs):
    files = sorted(p for p in outputs.rglob("*") if p.suffix in (".json", ".jsonl")   # the store's are zarr's
                   and not any(part.endswith(".zarr") for part in p.relative_to(outputs).parts))
    names = {p.name for p in files}
    assert {"metrics.jsonl", "best.json", "seeds.json", "admbench_output.json", "init_from.json",
            "predict_summary.json", "pred_set.json", "pred_ft.json"} <= names, names
    for path in files:
        text = path.read_text()
        lines = text.splitlines() if path.suffix == ".jsonl" else [text]
        for line in lines:
            strict_load(line)   # raises on a bare NaN / Infinity, naming it
    # the values that used to be NaN are there, as null
    row = json.loads((outputs / "set" / "seed-0" / "metrics.jsonl").read_text().splitlines()[-1])
    assert "val/t_rel_percent" in row and row["val/t_rel_percent"] is None
    record = strict_load((outputs / "pred_ft.json").read_text())
    assert record["pooled"]["kitti_drift"]["t_rel_percent"] is None
    seeds = strict_load((outputs / "set" / "seeds.json").read_text())
    assert seeds["aggregate"]["val/t_rel_percent"]["n_nonfinite"] == 1   # null counts as non-finite
