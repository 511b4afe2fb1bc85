"""`admbench view`: a recording of a store, a prediction folder and a run, read back with rerun's own reader."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.eval.trajectory_io import write_kitti
from admbench.ownership import write_marker
from admbench.predict import folder as pf
from admbench.store import ArraySpec, StoreWriter
from admbench.view.frame_errors import frame_errors
from admbench.view.points import lidar_to_body, subsample, to_world, vertex_points
from tests.train.fake_store import curving_poses

FRAMES = 6
H, W = 4, 16


def _lidar(rng, n: int) -> np.ndarray:
    """Vertex images with a known number of filled pixels: every other pixel of row 0 is empty."""
    lidar = np.zeros((n, 6, H, W), np.float16)
    lidar[:, 3:6] = rng.uniform(2, 20, (n, 3, H, W)).astype(np.float16)
    lidar[:, 3:6, 0, ::2] = 0
    return lidar


def make_store(path: Path, sequences=("a", "b/c")) -> Path:
    """A complete store of two short sequences with LiDAR, camera and radar (radar invalid on frame 2)."""
    writer = StoreWriter(path, dataset="toy", params={"toy": 1}, shard_frames=4)
    arrays = [ArraySpec("time", (), "float64"), ArraySpec("pose", (4, 4), "float64"),
              ArraySpec("frame_valid", (), "bool"),
              ArraySpec("lidar", (6, H, W), "float16", image=True), ArraySpec("lidar_valid", (), "bool"),
              ArraySpec("rgb", (3, 5, 7), "uint8", image=True), ArraySpec("rgb_valid", (), "bool"),
              ArraySpec("radar_bev", (3, 6, 6), "float16", image=True), ArraySpec("radar_valid", (), "bool")]
    rng = np.random.default_rng(0)
    for i, name in enumerate(sequences):
        poses, _, _ = curving_poses(FRAMES, i)
        radar_valid = np.ones(FRAMES, bool)
        radar_valid[2] = False
        data = {"time": 100.0 + 0.1 * np.arange(FRAMES), "pose": poses, "frame_valid": np.ones(FRAMES, bool),
                "lidar": _lidar(rng, FRAMES), "lidar_valid": np.ones(FRAMES, bool),
                "rgb": rng.integers(0, 255, (FRAMES, 3, 5, 7), dtype=np.uint8), "rgb_valid": np.ones(FRAMES, bool),
                "radar_bev": rng.uniform(0, 3, (FRAMES, 3, 6, 6)).astype(np.float16), "radar_valid": radar_valid}
        writer.sequence(name, FRAMES, arrays, {"split": "test", "T_body_lidar": np.eye(4).tolist()})
        for s in range(0, FRAMES, 4):
            writer.write_block(name, s, {k: v[s:s + 4] for k, v in data.items()}, {"n": min(4, FRAMES - s)})
    writer.finish({"statistics": {}}, {})
    return path


def make_predictions(out: Path, store: Path, checkpoint: Path, sequence: str = "a") -> Path:
    """A complete prediction folder of ``sequence`` (a drifting copy of the store's poses) with router weights."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from admbench.store import open_store

    gt = open_store(store).read(sequence, "pose")
    pred = gt.copy()
    pred[:, 0, 3] += 0.1 * np.arange(FRAMES)            # 0.1 m more per frame along x
    pf.prepare(out, {"identity": {"x": 1}})
    write_kitti(out / "trajectories" / f"{sequence}.txt", pred)
    write_kitti(out / "ground_truth" / f"{sequence}.txt", gt)
    weights = np.full(FRAMES, np.nan)
    weights[1:] = 0.25
    (out / "router_weights").mkdir()
    pq.write_table(pa.table({"frame": np.arange(FRAMES), "translation/lidar": weights,
                             "translation/rgb": 1 - weights, "rotation/lidar": weights,
                             "rotation/rgb": 1 - weights}), out / "router_weights" / f"{sequence}.parquet")
    pf.write_record(out, {"sequences": [sequence], "poses": {sequence: FRAMES},
                          "checkpoint_identity": {"path": str(checkpoint.resolve())},
                          "stores": [{"path": str(store.resolve()), "content_hash": {sequence: "h"}}]})
    return out


# ---------------------------------------------------------------- without rerun

def test_points_come_from_filled_vertex_pixels_placed_by_the_pose():
    lidar = _lidar(np.random.default_rng(1), 1)[0]
    pts = vertex_points(lidar)
    assert pts.shape == (H * W - W // 2, 3)                      # the empty pixels are left out
    pose = np.eye(4)
    pose[:3, 3] = [10.0, 0.0, 0.0]
    T = np.eye(4)
    T[2, 3] = 1.5
    world = to_world(pts[:1], pose, T)
    assert np.allclose(world[0], pts[0] + [10.0, 0.0, 1.5], atol=1e-4)
    assert len(subsample(pts, 7)) == 7 and len(subsample(pts, None)) == len(pts)
    assert lidar_to_body({"T_cam0_velo": T.tolist()})[1] == "T_cam0_velo"
    assert lidar_to_body({"extrinsics": {"T_body_lidar": T.tolist()}})[1] == "T_body_lidar"
    assert lidar_to_body({})[1] is None


def test_frame_errors_measure_drift_per_frame():
    gt, _, _ = curving_poses(5, 0)
    pred = gt.copy()
    pred[:, :3, 3] += np.array([0.0, 0.0, 1.0]) * np.arange(5)[:, None]
    errors = frame_errors(gt, pred)
    assert np.allclose(errors["position_m"], np.arange(5), atol=1e-9)
    assert np.isnan(errors["rpe_translation_m"][0]) and np.all(errors["rpe_translation_m"][1:] > 0.5)
    assert np.allclose(frame_errors(gt, gt)["rpe_rotation_deg"][1:], 0.0, atol=1e-9)


def test_missing_rerun_names_the_pip_command(tmp_path, monkeypatch, capsys):
    store = make_store(tmp_path / "s.zarr")
    monkeypatch.setitem(sys.modules, "rerun", None)          # import rerun raises ImportError
    assert main(["view", str(store), "-o", str(tmp_path / "v.rrd")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f'{sys.executable} -m pip install "rerun-sdk>=' in err, err
    assert not (tmp_path / "v.rrd").exists()


@pytest.mark.parametrize("what, expected", [
    ("missing", "no such file or folder"),
    ("plain", "not a store (admbench preprocess), a prediction folder"),
    ("run", "no prediction folder made from this run"),
])
def test_bad_sources_are_one_line(tmp_path, capsys, what, expected):
    path = tmp_path / what
    if what == "plain":
        path.mkdir()
    elif what == "run":
        write_marker(path, "run")
    assert main(["view", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and expected in err, err


# ---------------------------------------------------------------- with rerun

def _read_back(path: Path) -> dict[str, set[int]]:
    """{entity path: frame indices it has data at} (-1 for static data), through rerun's own reader."""
    rr = pytest.importorskip("rerun", reason="rerun-sdk is not installed (pip install 'admbench[view]')")
    out: dict[str, set[int]] = {}
    try:
        from rerun.chunk import RrdReader
    except ImportError:                                   # rerun < 0.32: the dataframe API
        recording = rr.dataframe.load_recording(str(path))
        for col in recording.schema().component_columns():
            out.setdefault(col.entity_path, set())
        table = recording.view(index="frame", contents="/**").select().read_all()
        for name in table.column_names:
            if ":" in name:
                entity = name.split(":")[0]
                frames = table.column("frame").to_pylist()
                out.setdefault(entity, set()).update(f for f, v in zip(frames, table.column(name).to_pylist())
                                                     if v is not None)
        return out
    for chunk in RrdReader(path).stream():
        frames = out.setdefault(chunk.entity_path, set())
        if chunk.is_static:
            frames.add(-1)
        elif "frame" in chunk.timeline_names:
            frames.update(chunk.to_record_batch().column("frame").to_pylist())
    return out


@pytest.fixture
def rerun_sdk():
    return pytest.importorskip("rerun", reason="rerun-sdk is not installed (pip install 'admbench[view]')")


def test_store_recording_has_every_sensor_on_the_frame_timeline(rerun_sdk, tmp_path, capsys):
    store = make_store(tmp_path / "s.zarr")
    out = tmp_path / "views" / "s.rrd"
    assert main(["view", str(store), "-s", "b/c", "-o", str(out), "--max-points", "10"]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    got = _read_back(out)
    every = set(range(FRAMES))
    assert got["/b/c/world/lidar"] == every and got["/b/c/camera/rgb"] == every
    assert got["/b/c/radar/density"] == every - {2}               # radar invalid on frame 2
    assert got["/b/c/world/ground_truth"] == {-1}
    assert not any(path.startswith("/a/") for path in got)         # only the sequence asked for
    assert not list(out.parent.glob("*.partial*"))
    try:
        from rerun.chunk import RrdReader
    except ImportError:
        return
    sizes = [len(c.to_record_batch().column("Points3D:positions")[0]) for c in RrdReader(out).stream()
             if c.entity_path == "/b/c/world/lidar"]
    assert sizes and max(sizes) <= 10                               # --max-points


def test_prediction_recording_has_trajectories_router_weights_and_errors(rerun_sdk, tmp_path, capsys):
    store = make_store(tmp_path / "s.zarr")
    run = tmp_path / "runs" / "r"
    write_marker(run, "run")
    preds = make_predictions(tmp_path / "predictions" / "p", store, run / "checkpoints" / "epoch_0001.pt")
    out = tmp_path / "p.rrd"
    assert main(["view", str(preds / "trajectories"), "-o", str(out), "--every", "2"]) == 0
    got = _read_back(out)
    assert got["/a/world/prediction"] == {-1} and got["/a/world/ground_truth"] == {-1}
    assert got["/a/world/lidar"] == {0, 2, 4}                     # --every 2, sensors from the record's store
    assert got["/a/router/translation/lidar"] == {2, 4}           # frame 0 has no router weight
    assert got["/a/errors/position_m"] == {0, 2, 4} and "/a/errors/rpe_rotation_deg" in got
    # a run shows its newest prediction folder, found beside runs/ (as the demo lays them out)
    out_run = tmp_path / "r.rrd"
    capsys.readouterr()
    assert main(["view", str(run), "-o", str(out_run)]) == 0
    assert f"showing its newest prediction folder, {preds}" in capsys.readouterr().out
    assert _read_back(out_run)["/a/router/rotation/rgb"] == set(range(1, FRAMES))


def test_a_250_frame_store_records_in_seconds(rerun_sdk, tmp_path):
    import time

    from admbench.view import record_view
    from tests.train.fake_store import make_fake_store

    store = make_fake_store(tmp_path / "long.zarr", {"x": "test"}, frames=250, lidar_hw=(64, 512), shard=64)
    start = time.perf_counter()
    summary = record_view(store, tmp_path / "long.rrd", every=2, max_points=5000)
    assert summary.frames == {"x": 125}
    assert time.perf_counter() - start < 30


def test_spawn_without_a_display_says_how_to_write_a_file(rerun_sdk, tmp_path, monkeypatch, capsys):
    store = make_store(tmp_path / "s.zarr")
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(store), "--spawn"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--spawn needs a display" in err and "rerun view.rrd" in err
