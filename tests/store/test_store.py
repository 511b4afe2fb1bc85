"""Store writer/reader/pipeline on a toy source: layout, refusals, lazy reads, invalid frames."""

from __future__ import annotations

import json

import numpy as np
import pytest
import zarr

from admbench.errors import InputError
from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
from admbench.store import FORMAT_KEY, FORMAT_VERSION, StoreError, check_store, open_store
from tests.store.helpers import SMALL, toy_spec


def test_store_layout_and_reader(tmp_path):
    out = tmp_path / "s.zarr"
    summary = run_preprocess(SMALL, PreprocessRequest(toy_spec(10, sensors=("lidar", "imu", "rgb")), out,
                                                      progress=False))
    assert summary.frames == 13
    store = open_store(out)
    assert store.attrs[FORMAT_KEY] == FORMAT_VERSION and store.complete
    assert store.sequences() == ["a", "b/c"]
    seq = store["a"]
    assert len(seq) == 10 and seq.attrs["split"] == "train"
    assert seq.arrays["lidar"].shape == (10, 6, 16, 64) and seq.arrays["lidar"].dtype == np.float16
    assert seq.arrays["lidar"].chunks == (1, 6, 16, 64) and seq.arrays["lidar"].shards == (4, 6, 16, 64)
    assert seq.arrays["rgb"].shape == (10, 3, 8, 12) and seq.arrays["rgb"].dtype == np.uint8
    assert seq.arrays["imu"].shape == (10, 16, 6)
    assert store.read("a", "pose", 3, 5)[:, 0, 3].tolist() == [3.0, 4.0]
    assert store.read("a", "imu_valid").tolist() == [False] + [True] * 9
    assert np.allclose(store.read("a", "time"), 0.1 * np.arange(10))
    stats = store.statistics
    assert len(stats["lidar"]["mean"]) == 6 and len(stats["imu"]["std"]) == 6 and len(stats["rgb"]["mean"]) == 3
    assert abs(stats["imu"]["mean"][0]) < 0.2 and 0.8 < stats["imu"]["std"][0] < 1.2  # N(0, 1) samples
    assert not (out / "admbench_progress.json").exists()
    assert check_store(out) == []
    with pytest.raises(StoreError, match="no array"):
        store.read("a", "radar_bev")
    with pytest.raises(StoreError, match="outside"):
        store.read("a", "pose", 5, 11)


def test_refuses_other_version_and_incomplete(tmp_path):
    out = tmp_path / "s.zarr"
    run_preprocess(SMALL, PreprocessRequest(toy_spec(4), out, progress=False))
    root = zarr.open_group(str(out), mode="r+")
    root.attrs[FORMAT_KEY] = FORMAT_VERSION + 1
    with pytest.raises(StoreError, match=f"store format {FORMAT_VERSION + 1}, this admbench reads format"):
        open_store(out)
    root.attrs[FORMAT_KEY] = FORMAT_VERSION
    root.attrs["complete"] = False
    with pytest.raises(StoreError, match="incomplete store"):
        open_store(out)
    assert open_store(out, allow_incomplete=True).sequences() == ["a", "b/c"]
    assert any("incomplete" in p for p in check_store(out))
    with pytest.raises(StoreError, match="not an admbench store"):
        zarr.open_group(str(tmp_path / "plain.zarr"), mode="w")
        open_store(tmp_path / "plain.zarr")


def test_bad_frame_stops_and_leaves_incomplete(tmp_path):
    out = tmp_path / "s.zarr"
    with pytest.raises(InputError, match="toy/6.bin, frame 6: toy failure"):
        run_preprocess(SMALL, PreprocessRequest(toy_spec(10, bad={6}), out, progress=False))
    with pytest.raises(StoreError, match="incomplete"):
        open_store(out)
    progress = json.loads((out / "admbench_progress.json").read_text())
    assert progress["sequences"]["a"]["frames_done"] == 4  # the block holding frame 6 was not journalled


def test_bad_frame_marked_when_asked(tmp_path):
    out = tmp_path / "s.zarr"
    summary = run_preprocess(SMALL, PreprocessRequest(toy_spec(10, bad={6}), out, progress=False, on_error="mark"))
    store = open_store(out)
    valid = store.read("a", "frame_valid")
    assert valid.tolist() == [True] * 6 + [False] + [True] * 3
    assert "toy failure" in store["a"].attrs["invalid_frames"]["6"]
    assert not store.read("a", "lidar", 6, 7).any()
    assert "invalid frame 6" in summary.format()
    assert check_store(out) == []


def test_resume_refuses_changed_parameters(tmp_path):
    out = tmp_path / "s.zarr"
    with pytest.raises(InputError):
        run_preprocess(SMALL, PreprocessRequest(toy_spec(10, bad={6}), out, progress=False))
    other = {**SMALL, "lidar": {"height": 16, "width": 32}}
    with pytest.raises(StoreError, match="lidar.width: 64 then, 32 now"):
        run_preprocess(other, PreprocessRequest(toy_spec(10), out, progress=False))
    run_preprocess(SMALL, PreprocessRequest(toy_spec(10), out, progress=False))  # same parameters: resumes
    assert open_store(out).complete
    from admbench.store.writer import CompleteStore

    with pytest.raises(CompleteStore, match="already complete, made with the same data and parameters"):
        run_preprocess(SMALL, PreprocessRequest(toy_spec(10), out, progress=False))
    with pytest.raises(StoreError, match=r"complete store, made with other parameters \(lidar.width: 64 then, 32 now"):
        run_preprocess(other, PreprocessRequest(toy_spec(10), out, progress=False))


def test_workers_give_identical_arrays(tmp_path):
    a, b = tmp_path / "a.zarr", tmp_path / "b.zarr"
    run_preprocess(SMALL, PreprocessRequest(toy_spec(9, sensors=("lidar", "imu", "rgb")), a, progress=False, workers=1))
    run_preprocess(SMALL, PreprocessRequest(toy_spec(9, sensors=("lidar", "imu", "rgb")), b, progress=False, workers=2))
    sa, sb = open_store(a), open_store(b)
    for seq in sa.sequences():
        assert sa[seq].attrs["content_hash"] == sb[seq].attrs["content_hash"]
        for name in sa[seq].arrays:
            assert np.array_equal(sa.read(seq, name), sb.read(seq, name))
    assert sa.statistics == sb.statistics
