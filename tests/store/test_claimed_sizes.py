"""Sizes and names a store's metadata claims are bounded before they size anything (no hang, no path escape)."""

from __future__ import annotations

import json
import shutil
import time

import pytest

from admbench.cli.main import main
from admbench.output_paths import name_problem
from admbench.store import StoreError, open_store
from admbench.store.bounds import MAX_FRAMES
from tests.train.fake_store import make_fake_store


@pytest.fixture(scope="module")
def intact(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("claims") / "intact.zarr", frames=24)


def _edit(store, path, edit):
    meta = store / path / "zarr.json"
    doc = json.loads(meta.read_text())
    edit(doc)
    meta.write_text(json.dumps(doc))


def _copy(intact, tmp_path, name="edited.zarr"):
    store = tmp_path / name
    shutil.copytree(intact, store)
    return store


def test_a_claimed_trillion_frames_is_refused_at_once(intact, tmp_path, capsys):
    store = _copy(intact, tmp_path)
    _edit(store, "a", lambda d: d["attributes"].update(frames=10**12))
    for array in ("pose", "time", "frame_valid"):
        _edit(store / "a", array, lambda d: d.__setitem__("shape", [10**12, *d["shape"][1:]]))
    t0 = time.perf_counter()
    with pytest.raises(StoreError,
                       match=rf"sequence a: frame count 1000000000000 is not an integer in 0..{MAX_FRAMES}"):
        open_store(store)["a"]
    assert main(["inspect", str(store), "--check"]) != 0
    err = capsys.readouterr().err
    assert "frame count 1000000000000" in err and "Traceback" not in err
    assert time.perf_counter() - t0 < 30


def test_an_array_shape_that_disagrees_with_the_frame_count_is_refused_before_its_shards_are_listed(intact, tmp_path):
    store = _copy(intact, tmp_path)
    _edit(store / "a", "pose", lambda d: d.__setitem__("shape", [10**6, *d["shape"][1:]]))
    with pytest.raises(StoreError, match=r"sequence a, array pose: shape \(1000000, 4, 4\) does not hold"):
        open_store(store)


def test_a_huge_frame_is_refused(intact, tmp_path):
    store = _copy(intact, tmp_path)
    _edit(store / "a", "pose", lambda d: d.__setitem__("shape", [d["shape"][0], 100000, 100000]))
    with pytest.raises(StoreError, match=r"array pose: one frame of shape \(100000, 100000\)"):
        open_store(store)


@pytest.mark.parametrize("bad", ["../../../x", "/etc/passwd", "a/../b", "", ".hidden", "a\\b", "a//b"])
def test_a_sequence_name_that_would_be_a_path_out_is_refused(intact, tmp_path, capsys, bad):
    store = _copy(intact, tmp_path)
    _edit(store, "", lambda d: d["attributes"].__setitem__("sequences", [bad, *d["attributes"]["sequences"]]))
    with pytest.raises(StoreError, match="the root attribute 'sequences' holds"):
        open_store(store)
    assert main(["inspect", str(store)]) != 0
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.parametrize("good", ["00", "05", "Town01/ClearNoon/static", "drive_0027", "bag.2024-01-01", "a+b"])
def test_dataset_names_are_sequence_names(good):
    assert name_problem(good) is None


def test_a_damaged_shard_frames_is_refused(intact, tmp_path):
    store = _copy(intact, tmp_path)
    _edit(store, "", lambda d: d["attributes"].__setitem__("shard_frames", 0))
    with pytest.raises(StoreError, match="shard_frames 0 is not an integer"):
        open_store(store)


def test_a_shard_that_may_not_be_read_is_not_called_damaged(intact, monkeypatch):
    """Permission denied (as the OS raises it through zarr) is its own words, not "damaged, rebuild it"."""
    import zarr

    from admbench.store import check_store

    real = zarr.Array.__getitem__

    def denied(self, key):
        if self.basename == "pose":
            raise PermissionError(13, "Permission denied", "a/pose/c/0/0/0")
        return real(self, key)

    monkeypatch.setattr(zarr.Array, "__getitem__", denied)
    with pytest.raises(StoreError, match="permission denied") as caught:
        open_store(intact)["a"].read("pose", 0, 4)
    assert "damaged, rebuild" not in str(caught.value) and "a/pose/c/0/0/0" in str(caught.value)
    problems = check_store(intact)
    assert any("permission denied" in p for p in problems) and not any("corrupt" in p for p in problems), problems


@pytest.mark.parametrize("edit", ["statistics", "split", "params", "calibration"])
def test_edited_metadata_is_refused_by_open_and_by_check(intact, tmp_path, capsys, edit):
    """Everything a result depends on is hashed: statistics, a split, the parameters, a sequence's attributes."""
    from admbench.store import check_store

    store = _copy(intact, tmp_path)
    if edit == "statistics":
        _edit(store, "", lambda d: d["attributes"]["statistics"]["imu"]["std"].__setitem__(0, 2.0))
    elif edit == "split":
        _edit(store, "c", lambda d: d["attributes"].__setitem__("split", "train"))
    elif edit == "params":
        _edit(store, "", lambda d: d["attributes"]["params"].__setitem__("lidar_hw", [8, 33]))
    else:
        _edit(store, "a", lambda d: d["attributes"].__setitem__("T_cam0_imu", [[1.0]]))
    with pytest.raises(StoreError, match="differs from what was written"):
        open_store(store)
    assert any("edited after preprocessing" in p for p in check_store(store))
    assert main(["inspect", str(store), "--check"]) != 0
    assert "differs from what was written" in capsys.readouterr().err + capsys.readouterr().out


def test_an_intact_store_passes_its_metadata_hash(intact):
    from admbench.store import check_store
    from admbench.store.reader import metadata_problem

    store = open_store(intact)
    assert store.attrs["metadata_hash"] and metadata_problem(store) is None
    assert not any("metadata" in p for p in check_store(intact))
