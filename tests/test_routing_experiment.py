"""`admbench experiment routing` on a small store: the degradation-trained twin is the robust one.

From scratch at this budget (3 drives x 70 frames, 3 epochs, no pretraining) the model does not lean on
the gyro yet and the router does not move the IMU's weight reliably (rotation x1.01 / x0.89 / x0.85 for
seeds 0 / 1 / 2, measured with `--seeds 0,1,2`); what training with the degradation buys in every seed is
robustness: degrading the IMU on every other span moves the degradation-trained model's ATE by 0.01 / 1.74 /
0.57 m and the clean-trained one's by 0.52 / 6.14 / 1.51 m (ratio 0.02 / 0.28 / 0.38) on this 2-core AVX2 machine.
On an AVX-512 machine under ATEN_CPU_CAPABILITY=avx2 (another real kernel path) seed 0 gave the opposite: the
degradation-trained twin's gap 0.107 m, the clean-trained model's -0.004 m. A direction that flips with the CPU
is not a property of the experiment, so the slow test asserts the experiment's machinery (both twins trained,
predicted clean and degraded on the same steps, their weights and gaps recorded consistently), not which twin
moves less. The router's lowering of the
IMU weight needs a model that relies on the IMU; it is asserted on the demo's pretrained and fine-tuned model
(tests/test_demo.py, from the spread over seeds and CPU kernel settings in docs/model.md).

These figures were measured without the gyro and scan priors (`model.imu_prior: none`, `model.lidar_prior: none`,
tiny's form before it took them), and the test runs that form: with the priors the degraded gyro is the rotation
itself, a different experiment, not measured over seeds here."""

import json

import pytest

from admbench.cli.main import main
from admbench.synth import generate_kitti
from admbench.synth.trajectory import MotionLimits
from admbench.synth.world import WorldOptions


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("routing")
    raw = tmp / "raw"
    # The plain street: the learned thresholds below were measured over seeds on it (module docstring).
    generate_kitti(raw, sequences=("00", "01", "02", "05"), frames=70, seed=3, image_size=(160, 48), lidar_beams=32,
                   lidar_columns=384, shadows=False, motion=MotionLimits(stop_probability=0.0),
                   world=WorldOptions.plain())
    out = tmp / "kitti.zarr"
    assert main(["preprocess", "kitti", str(raw / "odometry" / "dataset"), "--raw", str(raw / "raw"), "-o", str(out),
                 "--no-progress", "-j", "2", "--lidar-height", "32", "--lidar-width", "128",
                 "--rgb-height", "32", "--rgb-width", "96"]) == 0
    return out


def test_bad_degradation_is_one_clear_line(tmp_path, capsys):
    assert main(["experiment", "routing", str(tmp_path / "none.zarr"), "-o", str(tmp_path / "out"),
                 "--train-sequences", "00", "--test-sequences", "05", "--degrade", "rgb=blur"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown kind 'blur'" in err[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_both_twins_are_trained_and_compared_on_the_same_degraded_steps(store, tmp_path):
    out = tmp_path / "exp"
    assert main(["experiment", "routing", str(store), "-o", str(out), "--train-sequences", "00,01,02",
                 "--test-sequences", "05", "--degrade", "imu=noise:2", "--prob", "0.5", "--epochs", "3", "--span", "12",
                 "--set", "model.imu_prior=none", "--set", "model.lidar_prior=none"]) == 0   # the form measured above
    res = json.loads((out / "routing.json").read_text())
    head = res["headline"]
    # which twin moves less flips with the CPU's kernels (module docstring): recorded, not asserted
    assert set(head["ate_gap_m"]) == {"degradation-trained", "clean-trained"}
    assert all(isinstance(v, float) and v == v for v in head["ate_gap_m"].values()), head
    for model in res["models"].values():
        for branch, w in model["weights"].items():
            assert 0.0 < w["degraded"] < 1.0 and w["ratio"] == pytest.approx(w["degraded"] / w["clean"]), branch
    assert head["weight_ratio"]["rotation"] == res["models"]["degradation-trained"]["weights"]["rotation"]["ratio"]
    assert (out / "routing_fig5.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    meta = json.loads((out / "predictions" / "degradation_trained" / "degraded" / "predict_summary.json").read_text())
    assert meta["test_degradation"]["degradations"] == ["imu=noise:2"]
    assert meta["training_augment"]["degrade_prob"] == 0.5


def _fake_result(ratio_rot: float, gap_trained: float, gap_clean: float) -> dict:
    w = lambda r: {"clean": 0.4, "degraded": 0.4 * r, "ratio": r}  # noqa: E731
    drift = {"clean": {"t_rel_percent": 10.0}, "degraded": {"t_rel_percent": 12.0}}
    return {"models": {m: {"weights": {"rotation": w(ratio_rot), "translation": w(0.9)}, "drift": drift}
                       for m in ("degradation-trained", "clean-trained")},
            "headline": {"sensor": "rgb", "t_rel_gap_percent": {"degradation-trained": gap_trained,
                                                                "clean-trained": gap_clean}}}


def test_seed_summary_reports_each_seed_the_spread_and_what_held_in_all():
    from admbench.experiments.routing_seeds import summarise

    res = summarise({0: _fake_result(0.4, 1.0, 5.0), 1: _fake_result(0.6, 2.0, 3.0), 2: _fake_result(1.1, 4.0, 3.0)})
    rot = res["models"]["degradation-trained"]["weights"]["rotation"]["ratio"]
    assert rot["per_seed"] == {0: 0.4, 1: 0.6, 2: 1.1}
    agg = res["headline"]["weight_ratio"]["rotation"]
    assert agg["n"] == 3 and agg["mean"] == pytest.approx(0.7) and agg["min"] == 0.4 and agg["max"] == 1.1
    assert agg["std"] == pytest.approx(0.360555, rel=1e-5)            # sample std over the seeds
    assert res["headline"]["sensor"] == "rgb"                           # the degraded sensor, named
    held = res["headline"]["in_every_seed"]
    assert held["weight_falls_translation"] and not held["weight_falls_rotation"]   # seed 2: x1.1
    assert not held["degradation_trained_gap_smaller"]                                       # seed 2: 4 > 3
    assert summarise({0: _fake_result(0.4, 1.0, 5.0)})["headline"]["in_every_seed"]["degradation_trained_gap_smaller"]


@pytest.mark.slow
def test_routing_over_seeds_writes_each_seed_and_the_aggregate(store, tmp_path):
    out = tmp_path / "exp"
    args = ["experiment", "routing", str(store), "-o", str(out), "--train-sequences", "00,01", "--test-sequences", "05",
            "--epochs", "1", "--span", "12", "--seeds", "0,1"]
    assert main(args) == 0
    index = json.loads((out / "seeds.json").read_text())
    assert index["seeds"] == [0, 1] and index["complete"] == [0, 1]
    per_seed = {s: json.loads((out / f"seed-{s}" / "routing.json").read_text()) for s in (0, 1)}
    assert [r["setup"]["seed"] for r in per_seed.values()] == [0, 1]
    res = json.loads((out / "routing_seeds.json").read_text())
    ratio = res["models"]["degradation-trained"]["weights"]["rotation"]["ratio"]
    expected = [per_seed[s]["models"]["degradation-trained"]["weights"]["rotation"]["ratio"] for s in (0, 1)]
    assert [ratio["per_seed"][str(s)] for s in (0, 1)] == expected
    assert expected[0] != expected[1]                      # the seed really changes the training
    assert ratio["aggregate"]["mean"] == pytest.approx(sum(expected) / 2) and ratio["aggregate"]["n"] == 2
    mtime = (out / "seed-0" / "routing.json").stat().st_mtime_ns
    assert main(args) == 0                                 # a finished seed set is reused, not trained again
    assert (out / "seed-0" / "routing.json").stat().st_mtime_ns == mtime
