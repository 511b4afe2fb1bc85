"""CARLA-Loc through the shared pipeline into the store: check passes, Doppler, splits, resumability."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from carla_fake_town import make_fake_carla  # noqa: E402

from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess  # noqa: E402
from admbench.preprocess.readers.carla_loc import open_carla_loc  # noqa: E402
from admbench.preprocess.transforms.radar import RadarBEVParams  # noqa: E402
from admbench.store import check_store, open_store  # noqa: E402

SPEED = 6.0


def _params(spec):
    return {"lidar": spec.attrs["lidar_projection"], "rgb": {"height": 6, "width": 8}, "store": {"shard_frames": 8}}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("carla_store")
    raw = make_fake_carla(tmp / "raw", weathers=("ClearNoon", "RainyNight"), speed=SPEED)
    spec = open_carla_loc(raw)
    summary = run_preprocess(_params(spec), PreprocessRequest(spec, tmp / "c.zarr", workers=2, progress=False))
    return raw, tmp / "c.zarr", summary


def test_store_passes_check_and_holds_every_stream(built):
    _, store_path, summary = built
    assert check_store(store_path) == []
    store = open_store(store_path)
    assert store.sequences() == ["Town01/ClearNoon/static", "Town01/RainyNight/static",
                                 "Town05/ClearNoon/static", "Town05/RainyNight/static"]
    seq = store["Town05/RainyNight/static"]
    assert seq.attrs["split"] == "test" and seq.attrs["conditions"]["weather"] == "RainyNight"
    assert store.attrs["provenance"]["splits"]["test"] == ["Town05/ClearNoon/static", "Town05/RainyNight/static"]
    assert seq.arrays["radar_bev"].shape == (20, 3, 100, 64) and seq.arrays["lidar"].shape == (20, 6, 16, 180)
    assert store.attrs["params"]["radar"]["resolution"] == 1.0
    assert store.attrs["params"]["reader"]["input_handedness"] == "left"
    assert summary.frames_this_run == 80 and "radar_bev" in store.statistics


def test_stored_doppler_of_static_structure_is_minus_v_cos_azimuth(built):
    _, store_path, _ = built
    bev = open_store(store_path).read("Town01/ClearNoon/static", "radar_bev", 0, 20).astype(np.float64)
    p = RadarBEVParams()
    occ = bev[:, 0] > 0
    assert occ.sum() > 1000
    _, rows, cols = np.nonzero(occ)
    xc, yc = p.x_min + (rows + 0.5) * p.resolution, p.y_min + (cols + 0.5) * p.resolution
    expected = -SPEED * np.cos(np.arctan2(yc, xc))
    half = np.hypot(p.resolution, p.resolution) / 2 / np.hypot(xc, yc)
    tol = SPEED * (np.sin(np.radians(15) + half) * half + 1 - np.cos(np.radians(5))) + 0.02
    assert np.all(np.abs(bev[:, 2][occ] - expected) <= tol)


def test_resumed_run_gives_the_same_store(built, tmp_path):
    raw, store_path, _ = built
    spec = open_carla_loc(raw, towns=["Town01"], weathers=["ClearNoon"])
    full = run_preprocess(_params(spec), PreprocessRequest(spec, tmp_path / "a.zarr", progress=False))
    # simulate a crash after the first block: a second run must resume, not restart
    part = tmp_path / "b.zarr"
    import admbench.preprocess.pipeline as pl

    real = pl.StoreWriter.journal
    calls = {"n": 0}

    def crash_after_one(self, *a, **k):
        if calls["n"] == 1:
            raise KeyboardInterrupt
        calls["n"] += 1
        return real(self, *a, **k)

    pl.StoreWriter.journal = crash_after_one
    try:
        with pytest.raises(KeyboardInterrupt):
            run_preprocess(_params(spec), PreprocessRequest(spec, part, progress=False))
    finally:
        pl.StoreWriter.journal = real
    assert check_store(part) != []  # incomplete
    resumed = run_preprocess(_params(spec), PreprocessRequest(spec, part, progress=False))
    assert resumed.resumed_frames == 8 and check_store(part) == []
    a, b = open_store(tmp_path / "a.zarr"), open_store(part)
    name = "Town01/ClearNoon/static"
    assert a[name].attrs["content_hash"] == b[name].attrs["content_hash"]
    assert full.frames_this_run == 20


def test_the_pipeline_applies_the_readers_lidar_geometry_under_the_callers_params(tmp_path):
    """A library caller that names no range-image geometry gets the CARLA LiDAR's own, not KITTI's defaults."""
    raw = make_fake_carla(tmp_path / "raw", towns=("Town01",), speed=SPEED)
    spec = open_carla_loc(raw, sensors=("lidar", "imu"))
    geometry = spec.suggested_params["lidar"]
    assert geometry == spec.attrs["lidar_projection"] and geometry["height"] == 16
    run_preprocess({"store": {"shard_frames": 8}}, PreprocessRequest(spec, tmp_path / "a.zarr", progress=False))
    stored = open_store(tmp_path / "a.zarr").attrs["params"]["lidar"]
    assert {k: stored[k] for k in geometry} == geometry
    assert stored["fov_up_deg"] != 3.0 and stored["fov_down_deg"] != -25.0   # KITTI's HDL-64E defaults
    run_preprocess({"lidar": {"width": 90}, "store": {"shard_frames": 8}},
                   PreprocessRequest(spec, tmp_path / "b.zarr", progress=False))
    stored = open_store(tmp_path / "b.zarr").attrs["params"]["lidar"]
    assert stored["width"] == 90 and stored["fov_up_deg"] == geometry["fov_up_deg"]   # the caller's value wins
