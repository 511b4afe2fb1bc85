"""Damaged stores are never used silently: train, predict and inspect --check name array, sequence, shard."""

from __future__ import annotations

import shutil

import pytest

from admbench.cli.main import main
from admbench.store import StoreError, check_store, open_store
from tests.train.fake_store import make_fake_store

TINY = ["model.d_model=16", "model.expert_hidden=16", "model.ffn_hidden=16", "model.head_hidden=16",
        "model.router_hidden=16", "model.imu_hidden=16", "model.lidar_channels=[4,8,8]",
        "model.lidar_motion_channels=[8,8]", "train.window=4", "train.stride=2", "model.sensors=LIO"]
SHARD = "lidar/c/1/0/0/0"  # second shard (frames 16-23) of the LiDAR array


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("damage")
    store = make_fake_store(root / "intact.zarr", frames=24)
    args = ["train", "tiny", "--store", str(store), "--out", str(root / "run"), "--epochs", "1", "--quiet"]
    for s in TINY:
        args += ["--set", s]
    assert main(args) == 0
    return store, root / "run"


def _damaged(built, tmp_path, how: str):
    store = tmp_path / f"{how}.zarr"
    shutil.copytree(built[0], store)
    for seq in ("a", "b", "c"):
        shard = store / seq / SHARD
        if how == "deleted":
            shard.unlink()
        else:
            data = bytearray(shard.read_bytes())
            data[len(data) // 3] ^= 0x10
            shard.write_bytes(bytes(data))
    return store


def _train(store, out, capsys):
    args = ["train", "tiny", "--store", str(store), "--out", str(out), "--epochs", "1", "--quiet"]
    for s in TINY:
        args += ["--set", s]
    code = main(args)
    return code, capsys.readouterr().err


@pytest.mark.parametrize("how", ["deleted", "flipped"])
def test_train_predict_and_check_stop_on_damage(built, tmp_path, capsys, how):
    store = _damaged(built, tmp_path, how)
    code, err = _train(store, tmp_path / "r", capsys)
    assert code == 2 and "Traceback" not in err, err
    assert "array lidar, shard 1 (frames 16-23)" in err and "damaged" in err
    code = main(["predict", str(built[1]), str(store), "-o", str(tmp_path / "pred")])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and "array lidar, shard 1 (frames 16-23)" in err, err
    code = main(["inspect", str(store), "--check"])
    captured = capsys.readouterr()
    assert code == 1 and "Traceback" not in captured.err
    want = "shard file missing" if how == "deleted" else ("cannot be decoded", "differs from the hash")
    lines = [line for line in captured.err.splitlines() if "array lidar, shard 1 (frames 16-23)" in line]
    assert {line.split("sequence ")[1][0] for line in lines} == {"a", "b", "c"}
    assert all(any(w in line for w in ([want] if isinstance(want, str) else want)) for line in lines), lines


def test_eval_gt_store_stops_on_damaged_pose(built, tmp_path, capsys):
    store = tmp_path / "pose.zarr"
    shutil.copytree(built[0], store)
    (store / "a" / "pose" / "c" / "0" / "0" / "0").unlink()
    (tmp_path / "pred").mkdir()
    code = main(["eval", str(tmp_path / "pred"), "--gt", str(store)])
    err = capsys.readouterr().err
    assert code == 2 and "sequence a, array pose, shard 0 (frames 0-15): shard file missing" in err, err


def test_missing_array_metadata_is_named(built, tmp_path):
    store = tmp_path / "nometa.zarr"
    shutil.copytree(built[0], store)
    (store / "b" / "imu" / "zarr.json").unlink()
    problems = check_store(store)
    assert "sequence b, array imu: missing (its zarr.json is gone)" in problems, problems
    with pytest.raises(StoreError, match="sequence b, array imu: missing"):
        open_store(store)


def test_intact_store_passes_and_reads_are_checked_once(built):
    store = open_store(built[0])
    damage = [p for p in check_store(built[0]) if any(w in p for w in ("shard", "hash", "missing", "decoded"))]
    assert damage == []  # (the fake store's LiDAR is noise, so only damage findings are looked at)
    store.read("a", "lidar", 3, 5)
    assert store["a"]._verified == {("lidar", 0)}
    store.read("a", "lidar", 14, 18)
    assert store["a"]._verified == {("lidar", 0), ("lidar", 1)}
