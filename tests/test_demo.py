"""The end-to-end demo: the paper's tables hold measured rows next to reported ones, and learning is real.

Thresholds on learned numbers come from the spread measured by `scripts/demo_spread.py` (docs/model.md,
package data `admbench/eval/data/demo_spread.json`) on the demo as it is (the detailed street, tiny.yaml's gyro and
scan priors, mirrored fine-tuning windows, held-in validation and `best`): training seeds 0, 1, 2 natively on this
CPU (AVX2, where `ATEN_CPU_CAPABILITY=avx2` is the native path) and with no vector kernels
(`ATEN_CPU_CAPABILITY=default`, `ONEDNN_MAX_CPU_ISA=SSE41`): 6 runs. Over those, held-out t_rel 0.161-0.217 %
(asserted <= 1.0, 4.6x margin; the issue's bar is 3 %), r_rel 0.198-0.250 deg/100 m (asserted <= 0.5: twice the
gyro floor, 0.22) and t_rel within 0.96-1.30x of the priors alone (gyro + scan alignment, 0.167 %; asserted <= 2x).
With the priors a degraded gyro is the rotation itself: the degradation-trained twin's IMU rotation-weight ratio
ranged x0.99-x1.01, and degrading the IMU moved both twins alike (t_rel +33 to +47 points), so none of the three
routing claims is asserted: the test checks that the summary words each as not held.

The demo runs once per checkout into ``$ADMBENCH_DEMO_OUT`` (CI points it at the folder its README
demo run wrote, whose finished steps are then reused) or ``.admbench-cache/demo``; a folder made
with other settings is refused, so a reused run is always the default one. ``ADMBENCH_DEMO_TRAIN_SEED=N``
checks a demo trained with another seed (`DemoSettings.train_seed`).
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from admbench.demo import IMU_REFERENCE, PRIORS_REFERENCE, DemoSettings, run_demo

REPO = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.xdist_group("demo")   # one worker runs (or reuses) the demo for all of them


RUN_DEMO = """
import sys
from pathlib import Path
from admbench.demo import DemoSettings, run_demo
run_demo(Path(sys.argv[1]), DemoSettings(train_seed=int(sys.argv[2])), log=lambda line: None)
"""


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = Path(os.environ.get("ADMBENCH_DEMO_OUT", REPO / ".admbench-cache" / "demo"))
    settings = DemoSettings(train_seed=int(os.environ.get("ADMBENCH_DEMO_TRAIN_SEED", "0")))
    if not (out / "summary.json").is_file():
        # Made (or resumed) as `admbench demo` makes it, with every core: a test worker's thread share
        # (tests/conftest.py) would train with other summation orders, i.e. another run than the user's.
        env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
        subprocess.run([sys.executable, "-c", RUN_DEMO, str(out), str(settings.train_seed)], env=env, cwd=REPO,
                       check=True)
    return out, run_demo(out, settings, log=lambda *_: None)


@pytest.mark.slow
def test_tables_hold_measured_rows_next_to_reported_ones(demo):
    out, _ = demo
    for table in ("kitti_drift", "carla_ate", "rpe"):
        md = (out / "tables" / f"{table}.md").read_text()
        rows = [line for line in md.splitlines() if line.startswith("| ") and "---" not in line]
        measured = [r for r in rows if "| measured, synthetic |" in r]   # the demo's rows say what they ran on
        assert measured and any("| reported |" in r for r in rows), table
        assert not any("| measured |" in r for r in rows), table         # nothing passes for a KITTI measurement
        assert all("--" not in r.split("|")[3] for r in measured), f"{table}: a measured cell is empty"
        tex = (out / "tables" / f"{table}.tex").read_text()
        assert "\\toprule" in tex and "\\textbf{" in tex and "measured" in tex
        assert "measured" in (out / "tables" / f"{table}.csv").read_text()
    assert list((out / "plots").glob("trajectory_*.png")) and (out / "plots" / "drift_by_length.png").is_file()


@pytest.mark.slow
def test_learning_beats_zero_motion_and_constant_velocity(demo):
    _, summary = demo
    res = summary["kitti_test"]
    model = res[f"ADM-Fusion {DemoSettings().finetune_sensors}"]
    assert model["drift_segments"] > 0
    assert model["t_rel_percent"] <= 1.0, model   # held-out pooled drift: measured 0.161-0.217 % (module docstring)
    assert model["r_rel_deg_per_100m"] <= 0.5, model   # measured 0.198-0.250 deg/100 m; twice the gyro floor
    priors = res[PRIORS_REFERENCE]   # the priors alone: learning must not undo what its inputs give it
    assert model["t_rel_percent"] <= 2.0 * priors["t_rel_percent"], (model, priors)   # measured 0.96-1.30x
    imu = res[IMU_REFERENCE]   # the classical IMU reference row: the gyro's rotation, the accelerometer's drift
    assert imu["r_rel_deg_per_100m"] < 1.0 and imu["drift_segments"] > 0, imu
    for baseline in ("zero motion", "constant velocity"):
        assert model["t_rel_percent"] < res[baseline]["t_rel_percent"], (baseline, res)
        assert model["ate_raw_m"] < res[baseline]["ate_raw_m"], (baseline, res)


@pytest.mark.slow
def test_router_weights_are_logged_per_frame_for_every_condition(demo):
    out, summary = demo
    files = sorted((out / "predictions" / "carla_rlvio" / "router_weights").rglob("*.parquet"))
    assert len(files) == 6
    table = pq.read_table(files[0]).to_pandas()
    for branch in ("translation", "rotation"):
        cols = [c for c in table.columns if c.startswith(branch + "/")]
        assert len(cols) == 4
        total = table[cols].iloc[1:].sum(axis=1)
        assert ((total - 1.0).abs() < 1e-5).all()
    weights = summary["carla_camera_weights"]["translation"]   # weather changes the camera, so its weight
    assert set(weights) == {"ClearNoon", "FoggyNoon", "RainyNight"}
    assert all(0.0 < v < 1.0 and not math.isnan(v) for v in weights.values())
    timings = json.loads((out / "summary.json").read_text())["timings"]
    # a reused run (as in CI) keeps the times of the run that did the work, not the near-zero reuse times
    assert timings["synth_carla_s"] > 1.0 and timings["pretrain_s"] > 1.0 and timings["finetune_s"] > 1.0, timings


@pytest.mark.slow
def test_routing_experiment_compares_the_imu_weight_on_the_same_steps_for_both_twins(demo):
    out, summary = demo
    s = DemoSettings()
    head = summary["routing_headline"]
    assert head["degradation"] == s.degrade
    for key in ("weights", "weights_clean_trained"):
        for branch in ("translation", "rotation"):
            w = head[key][branch]
            assert 0.0 < w["clean"] < 1.0 and 0.0 < w["degraded"] < 1.0
            assert w["ratio"] == pytest.approx(w["degraded"] / w["clean"])
    for key in ("drift", "drift_clean_trained"):
        for condition in ("clean", "degraded"):
            assert head[key][condition]["t_rel_percent"] > 0
    # the paper's claim (the degradation-trained model lowers the IMU's rotation weight on degraded steps) is not
    # asserted on this run (it did not hold in every measured run, module docstring); the summary must word only
    # what held in every packaged run, and say that the ranges are the packaged record's, not this run's
    claims = summary["claims"]
    from admbench.demo_claims import held_in_every_run, measured_spread

    spread = measured_spread()
    assert claims["cited"] and "not this run's" in claims["cited_from"]
    held = held_in_every_run(list(spread["runs"].values()))
    assert claims["held_in_every_run"] == held
    falls = "falls on degraded steps in every measured run" in claims["statements"][1]
    assert falls == held["imu_rotation_weight_falls_for_degradation_trained_twin"], claims["statements"][1]
    smaller = "(in every run the smaller" in claims["statements"][2]
    assert smaller == held["degradation_moves_degradation_trained_twin_less"], claims["statements"][2]
    lo, hi = claims["ranges"]["heldout_r_rel_deg_per_100m"]
    assert f"{lo:.2f}-{hi:.2f} deg/100 m" in claims["statements"][3]
    # the clean-trained twin is the demo's own fine-tuning: same numbers as the table's row
    assert head["drift_clean_trained"]["clean"]["t_rel_percent"] == pytest.approx(
        summary["kitti_test"][f"ADM-Fusion {s.finetune_sensors}"]["t_rel_percent"])
    runs = out / "routing" / "predictions"
    trained = json.loads((runs / "degradation_trained" / "degraded" / "predict_summary.json").read_text())
    clean = json.loads((runs / "clean_trained" / "degraded" / "predict_summary.json").read_text())
    for meta in (trained, clean):
        assert meta["test_degradation"]["degradations"] == [s.degrade]
        assert set(meta["test_degradation"]["frames"]) == set(s.kitti_test)
    assert trained["test_degradation"]["frames"] == clean["test_degradation"]["frames"]   # the same steps
    assert trained["training_augment"]["degrade"] == [s.degrade]
    assert trained["training_augment"]["degrade_prob"] == s.degrade_prob
    assert clean["training_augment"]["degrade_prob"] == 0.0
    assert (out / "plots" / "routing_fig5.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "routing_s" in summary["timings"]


def test_a_reused_step_keeps_the_time_of_the_run_that_did_it(tmp_path):
    from admbench.demo import _Steps

    record = tmp_path / "steps" / "timings.json"
    first = _Steps(2, lambda *_: None, record)
    first.start("slow", "the work")
    first.start("other", "more work")
    first.finish()
    recorded = json.loads(record.read_text())
    again = _Steps(2, lambda *_: None, record)
    again.start("slow", "the work")
    again.reused()
    again.start("other", "more work")   # not reused: measured again
    timings = again.finish()
    assert timings["slow_s"] == recorded["slow_s"] and set(timings) == {"slow_s", "other_s"}
    record.write_text(json.dumps({"slow_s": 123.0, "other_s": 456.0}))
    third = _Steps(2, lambda *_: None, record)
    third.start("slow", "the work")
    third.reused()
    third.start("other", "more work")
    assert third.finish() == {"slow_s": 123.0, "other_s": third.timings["other_s"]} and third.timings["other_s"] < 456


def _spread(*ratios):
    base = {"heldout_t_rel_percent": 10.0, "heldout_r_rel_deg_per_100m": 9.0, "heldout_ate_m": 8.0,
            "ratio_translation_degradation_trained": 0.9, "ratio_rotation_clean_trained": 0.9,
            "ratio_translation_clean_trained": 0.95, "t_rel_gap_degradation_trained": 10.0,
            "t_rel_gap_clean_trained": 20.0}
    from admbench.demo_claims import code_fingerprint

    return {"code_fingerprint": code_fingerprint(),
            "runs": {f"native-s{i}": {"setting": "native", "seed": i, **base, "ratio_rotation_degradation_trained": r,
                                      "heldout_t_rel_percent": 10.0 + i}
                     for i, r in enumerate(ratios)}}


def test_claims_state_ranges_and_word_only_what_held_in_every_run():
    from admbench.demo_claims import claims

    this = {**_spread(0.5)["runs"]["native-s0"], "heldout_t_rel_percent": 30.0}
    held = claims(this, _spread(0.4, 0.6, 0.7))
    assert held["ranges"]["heldout_t_rel_percent"] == [10.0, 12.0]
    assert held["this_run_within_range"]["heldout_t_rel_percent"] is False     # 30 % lies outside 10-12 %
    assert held["this_run_within_range"]["ratio_rotation_degradation_trained"] is True
    assert ("falls on degraded steps in every measured run" in held["statements"][1]
            and "by x0.40-x0.70" in held["statements"][1])
    not_held = claims(this, _spread(0.4, 1.2))
    assert not not_held["held_in_every_run"]["imu_rotation_weight_falls_for_degradation_trained_twin"]
    assert "did not fall in every run" in not_held["statements"][1]
    assert claims(this, None)["cited"] is False
    measured = {**_spread(0.4), "demo_settings": {"seed": 0, "train_seed": 0, "kitti_frames": 250}}
    assert claims(this, measured, {"seed": 0, "train_seed": 3, "kitti_frames": 250})["cited"] is True
    assert claims(this, measured, {"seed": 0, "train_seed": 0, "kitti_frames": 60})["cited"] is False  # --quick
    other_code = claims(this, {**measured, "code_fingerprint": "0" * 64}, {"seed": 0, "train_seed": 0,
                                                                          "kitti_frames": 250})
    assert other_code["cited"] is False and "other code" in other_code["statements"][0]


def test_the_code_fingerprint_follows_code_not_docstrings(tmp_path):
    """A spread is cited only by the code it was measured with: a docstring or comment may change, a line of code
    (or a config value) may not."""
    import shutil

    from admbench.demo_claims import LEARNED_PATH, code_fingerprint

    root = tmp_path / "admbench"
    package = __import__("admbench").__path__[0]
    for entry in LEARNED_PATH:
        src = f"{package}/{entry}"
        (root / entry).parent.mkdir(parents=True, exist_ok=True)
        (shutil.copytree if "." not in entry else shutil.copyfile)(src, root / entry)
    assert code_fingerprint(root) == code_fingerprint()
    target = root / "windows" / "scan_alignment.py"
    text = target.read_text()
    target.write_text(text.replace('"""The LiDAR', '"""Reworded: the LiDAR', 1).replace("# a pixel with", "# one with"))
    assert code_fingerprint(root) == code_fingerprint()
    target.write_text(text.replace("MIN_PAIRS = 64", "MIN_PAIRS = 65"))
    assert code_fingerprint(root) != code_fingerprint()
    tiny = root / "configs" / "tiny.yaml"
    target.write_text(text)
    tiny.write_text(tiny.read_text().replace("d_model: 32", "d_model: 48"))
    assert code_fingerprint(root) != code_fingerprint()


@pytest.mark.slow
def test_every_json_file_the_demo_writes_is_strict_json(demo):
    """No bare NaN/Infinity anywhere (a missing value is null), so jq and JavaScript read every record."""
    out, _ = demo

    def refuse(name):
        raise ValueError(f"bare {name}")

    files = [p for p in out.rglob("*.json*") if p.suffix in (".json", ".jsonl") and ".zarr" not in str(p)]
    assert len(files) >= 10
    for path in files:
        lines = path.read_text().splitlines() if path.suffix == ".jsonl" else [path.read_text()]
        for line in filter(None, lines):
            try:
                json.loads(line, parse_constant=refuse)
            except ValueError as exc:
                raise AssertionError(f"{path.relative_to(out)}: {exc}") from None


def test_undefined_drift_is_explained_once():
    from admbench.demo import log_undefined_drift

    said = []
    log_undefined_drift({"model": {"drift_segments": 0}, "zero motion": {"drift_segments": 0}}, said.append)
    assert len(said) == 1 and "no held-out drive is 100 m long" in said[0]
    log_undefined_drift({"model": {"drift_segments": 12}}, said.append)
    assert len(said) == 1
