"""Whole arrays kept in memory after their first read give the bytes a read from disk gives, as fresh arrays."""

import numpy as np
import torch

from admbench.store import open_store
from admbench.windows.dataset import WindowDataset
from tests.train.fake_store import make_fake_store


def test_cached_reads_equal_disk_reads_and_are_fresh_arrays(tmp_path):
    path = make_fake_store(tmp_path / "s.zarr", frames=40)
    disk, mem = open_store(path), open_store(path, cache_bytes=2**30)
    for name in ("lidar", "imu", "pose", "time"):
        for start, stop in ((0, 5), (17, 40), (39, 40)):
            a, b = disk.read("a", name, start, stop), mem.read("a", name, start, stop)
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), (name, start, stop)
    held = mem.read("a", "lidar", 0, 3)
    held[:] = 0                                   # a caller may write into what it got
    assert mem.read("a", "lidar", 0, 3).tobytes() == disk.read("a", "lidar", 0, 3).tobytes()
    assert mem.cache.used == sum(int(mem["a"].arrays[n].nbytes) for n in ("lidar", "imu", "pose", "time"))


def test_the_budget_bounds_what_is_kept(tmp_path):
    path = make_fake_store(tmp_path / "s.zarr", frames=40)
    small = open_store(path, cache_bytes=1)
    assert small.read("a", "lidar", 0, 2).shape[0] == 2 and small.cache.used == 0 and not small["a"]._held


def test_windows_are_identical_with_and_without_the_cache(tmp_path):
    path = make_fake_store(tmp_path / "s.zarr", frames=30)
    a = WindowDataset([path], ["lidar", "imu"], window=4, stride=2, cache_mb=0)
    b = WindowDataset([path], ["lidar", "imu"], window=4, stride=2, cache_mb=64)
    assert len(a) == len(b) > 3
    for i in (0, len(a) - 1, 2, 1):
        x, y = a[i], b[i]
        for s in ("lidar", "imu"):
            assert torch.equal(x["inputs"][s], y["inputs"][s]) and torch.equal(x["valid"][s], y["valid"][s])
        assert torch.equal(x["target"], y["target"])
    assert b.store(0).cache.used > 0 and a.store(0).cache is None
    assert np.isfinite(b[0]["target"].numpy()).all()
