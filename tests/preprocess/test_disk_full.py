"""A full disk during preprocessing: one line, exit 2, no temporary files, the store incomplete but resumable
to the same arrays as an uninterrupted run."""

from __future__ import annotations

import errno

import pytest
import zarr.storage._local as zarr_local

from admbench.cli.main import main
from admbench.store import StoreError, open_store
from tests.preprocess.kitti_tree import odometry_tree


def _preprocess(root, out):
    return main(["preprocess", "kitti", str(root), "-o", str(out), "--no-progress", "--sensors", "lidar",
                 "--lidar-height", "8", "--lidar-width", "32", "--shard-frames", "2", "--workers", "1"])


@pytest.mark.parametrize("fail_in", ["shard", "journal"])
def test_full_disk_then_resume(real_fixtures, tmp_path, monkeypatch, capsys, fail_in):
    root = odometry_tree(real_fixtures, tmp_path)
    out = tmp_path / "s.zarr"
    real_put, real_open = zarr_local._put, open

    def full_disk_put(path, value, exclusive=False):
        if "lidar/c/2" in str(path).replace("\\", "/"):  # the second block's LiDAR shard
            path.parent.mkdir(parents=True, exist_ok=True)
            with zarr_local._atomic_write(path, "wb") as handle:  # zarr's own temp file, as a real write
                handle.write(bytes(value.as_buffer_like())[:10])
                raise OSError(errno.ENOSPC, "No space left on device")
        return real_put(path, value, exclusive)

    if fail_in == "shard":
        monkeypatch.setattr(zarr_local, "_put", full_disk_put)
    else:
        import admbench.store.writer as writer_module

        calls = {"n": 0}

        def full_disk_open(file, mode="r", *args, **kwargs):
            if str(file).endswith(".tmp") and "w" in mode:
                calls["n"] += 1
                if calls["n"] == 4:  # journal after the first block
                    handle = real_open(file, mode, *args, **kwargs)
                    handle.write("{\"partial")
                    handle.close()
                    raise OSError(errno.ENOSPC, "No space left on device", str(file))
            return real_open(file, mode, *args, **kwargs)

        monkeypatch.setattr(writer_module, "open", full_disk_open, raising=False)
    assert _preprocess(root, out) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert f"{out}: no space left on the device while writing the store" in err and "re-run" in err
    assert not [p for p in out.rglob("*") if p.suffix in (".tmp", ".partial") or ".partial" in p.name]
    with pytest.raises(StoreError, match="incomplete"):
        open_store(out)
    monkeypatch.undo()
    assert _preprocess(root, out) == 0
    assert _preprocess(root, tmp_path / "clean.zarr") == 0
    resumed, clean = open_store(out), open_store(tmp_path / "clean.zarr")
    assert resumed["00"].attrs["content_hash"] == clean["00"].attrs["content_hash"]
    assert (resumed.read("00", "lidar") == clean.read("00", "lidar")).all()


def test_full_disk_anywhere_else_is_one_line(tmp_path, monkeypatch, capsys):
    """Any other write that hits a full disk (here eval's JSON) ends as one line naming the file, exit 2."""
    import admbench.cli.eval as eval_cli
    from admbench.eval.trajectory_io import write_kitti
    from tests.train.fake_store import curving_poses

    poses, _, _ = curving_poses(12, seed=0)
    write_kitti(tmp_path / "gt" / "00.txt", poses)
    write_kitti(tmp_path / "est" / "00.txt", poses)
    target = tmp_path / "r.json"

    def full(path, text):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(eval_cli, "write_text_atomic", full)
    assert main(["eval", str(tmp_path / "est"), "--gt", str(tmp_path / "gt"), "--json", str(target)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"error: {target}: no space left on the device (No space left on device)"
    assert not target.exists()
