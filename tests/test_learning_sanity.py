"""The learning path works: the tiny model, trained from scratch on one synthetic drive of > 150 m, fits that drive.

A model that cannot fit the drive it trains on has a broken learning path (a sign, an axis, a unit, a mask),
whatever its budget. Measured on a 2-core AVX2 machine (tiny LIO with tiny.yaml's gyro prior; this drive, seed 0 of
the synthetic worlds, 250 frames, ~170 m; 15 epochs at stride 1, cosine lr), the last epoch's fit:
this test's own run 0.36 % t_rel, 0.004 deg/100 m r_rel; the same recipe on the demo's drive 00 (its store's
statistics) 0.59 % / 0.005 (training seed 0) and 0.26 % / 0.009 (seed 1); at constant lr the curve passes 1 % at
epoch 10 and moves 0.8-1.5 % after, hence the cosine schedule. Asserted: t_rel <= 1 % and r_rel <= 0.5 deg/100 m,
the bar a working learning path must clear. Other CPU kernel settings were not measured for this test. About 3
minutes on 2 idle cores. The scan prior is off (`model.lidar_prior=none`, tiny's default before it took the prior):
with it the translation would be the alignment's from the first step, and a broken learning path could pass.
"""

from __future__ import annotations

import pytest

from admbench.config import load_sections
from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
from admbench.preprocess.readers.kitti import open_kitti
from admbench.synth import generate_kitti
from admbench.synth.trajectory import MotionLimits
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training


@pytest.mark.slow
def test_the_tiny_model_fits_the_drive_it_trains_on(tmp_path):
    raw = tmp_path / "raw"
    generate_kitti(raw, sequences=("00",), frames=250, seed=0, image_size=(310, 94), lidar_beams=32,
                   lidar_columns=512, motion=MotionLimits(stop_probability=0.0), overwrite=True)
    store = tmp_path / "kitti.zarr"
    spec = open_kitti(raw / "odometry" / "dataset", raw_root=raw / "raw", sensors=("lidar", "imu"))
    run_preprocess({"lidar": {"height": 32, "width": 256}}, PreprocessRequest(spec, store, workers=1, progress=False))
    cfg = load_sections("tiny", ["model.sensors=LIO", "model.lidar_prior=none", "train.stride=1",
                                 "train.schedule=cosine", "train.logger=none"])
    result = run_training(cfg, TrainingRequest(tmp_path / "run", stores=[store], train_sequences=["00"],
                                               val_sequences=[], epochs=15, progress=False))
    last = result.history[-1]
    assert last["fit/drift_segments"] > 0, last   # the drive is long enough for 100 m segments
    assert last["fit/t_rel_percent"] <= 1.0, [round(r["fit/t_rel_percent"], 3) for r in result.history]
    assert last["fit/r_rel_deg_per_100m"] <= 0.5, last
