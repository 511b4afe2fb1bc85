"""One writer per store: a second writer stops naming the holder; a dead holder's lock is taken over."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys

import pytest

from admbench.cli.main import main
from admbench.errors import InputError
from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
from admbench.store import StoreError, StoreWriter, check_store, open_store
from admbench.store.lock import LOCK_FILE
from tests.store.helpers import SMALL, toy_spec


def _holding(path, **params):
    """A writer of `path` that stays open (as a running preprocess would)."""
    return StoreWriter(path, dataset="toy", params=params or {"x": 1}, shard_frames=4)


@pytest.mark.parametrize("how", ["same options", "other options", "overwrite"])
def test_second_writer_stops_naming_the_holder(tmp_path, how):
    out = tmp_path / "s.zarr"
    holder = _holding(out)
    kwargs = {"overwrite": True} if how == "overwrite" else {}
    params = dict(SMALL, lidar={"height": 8, "width": 32}) if how == "other options" else SMALL
    with pytest.raises(StoreError, match=f"another preprocess run is writing this store \\(pid {os.getpid()} on host "
                                         f"{socket.gethostname()}, started "):
        run_preprocess(params, PreprocessRequest(toy_spec(4), out, progress=False, **kwargs))
    assert (out / "zarr.json").is_file() and (out / LOCK_FILE).is_file()  # the holder's store is untouched
    holder.close()
    assert not (out / LOCK_FILE).exists()


def test_cli_second_writer_exits_2(real_fixtures, tmp_path, capsys):
    from tests.preprocess.kitti_tree import odometry_tree

    root = odometry_tree(real_fixtures, tmp_path)
    out = tmp_path / "s.zarr"
    holder = _holding(out)
    try:
        code = main(["preprocess", "kitti", str(root), "-o", str(out), "--overwrite", "--no-progress",
                     "--sensors", "lidar"])
    finally:
        holder.close()
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert f"another preprocess run is writing this store (pid {os.getpid()} on host {socket.gethostname()}" in err


def test_stale_lock_of_dead_process_is_taken_over(tmp_path):
    out = tmp_path / "s.zarr"
    with pytest.raises(InputError):
        # leaves an interrupted store
        run_preprocess(SMALL, PreprocessRequest(toy_spec(10, bad={6}), out, progress=False))
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (out / LOCK_FILE).write_text(json.dumps({"pid": dead.pid, "host": socket.gethostname(), "started": "then"}))
    lines = []
    run_preprocess(SMALL, PreprocessRequest(toy_spec(10), out, progress=False, echo=lines.append))
    assert any(f"took over the lock of a run that no longer runs (pid {dead.pid}" in line for line in lines)
    assert open_store(out).complete and check_store(out) == [] and not (out / LOCK_FILE).exists()


def test_lock_of_other_host_is_respected(tmp_path):
    out = tmp_path / "s.zarr"
    out.mkdir()
    (out / LOCK_FILE).write_text(json.dumps({"pid": 1, "host": "elsewhere", "started": "2026-01-01T00:00:00Z"}))
    with pytest.raises(StoreError, match="pid 1 on host elsewhere"):
        run_preprocess(SMALL, PreprocessRequest(toy_spec(4), out, progress=False))


def test_a_lock_naming_a_pid_beyond_any_process_is_stale(tmp_path):
    from admbench.store.lock import StoreLock

    (tmp_path / LOCK_FILE).write_text(f'{{"pid": {"9" * 400}, "host": "{socket.gethostname()}", "started": "then"}}')
    lock = StoreLock(tmp_path)
    lock.acquire()  # a damaged pid is no running process: taken over, not a traceback
    assert "took over the lock of a run that no longer runs" in lock.notice
    lock.release()
    assert not (tmp_path / LOCK_FILE).exists()
