"""The store's bytes do not depend on the engine or worker count; a Dask worker killed mid-block is redone."""

from __future__ import annotations

from pathlib import Path

import pytest

from admbench.errors import InputError
from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
from admbench.store import StoreError, open_store
from tests.store.helpers import SMALL, toy_spec

SENSORS = ("lidar", "imu", "rgb")


def store_bytes(path: Path) -> dict[str, bytes]:
    """Every file of a store (metadata, shards) by relative path."""
    return {p.relative_to(path).as_posix(): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "one.zarr"
    run_preprocess(SMALL, PreprocessRequest(toy_spec(18, sensors=SENSORS, bad_lidar={5}), out, progress=False,
                                            on_error="mark"))
    return store_bytes(out)


def test_local_workers_give_identical_bytes(reference, tmp_path):
    out = tmp_path / "two.zarr"
    run_preprocess(SMALL, PreprocessRequest(toy_spec(18, sensors=SENSORS, bad_lidar={5}), out, progress=False,
                                            on_error="mark", workers=2))
    got = store_bytes(out)
    assert sorted(got) == sorted(reference)
    assert [k for k in reference if got[k] != reference[k]] == []


@pytest.mark.slow
def test_dask_local_cluster_gives_identical_bytes(reference, tmp_path):
    lines = []
    out = tmp_path / "dask.zarr"
    run_preprocess(SMALL, PreprocessRequest(toy_spec(18, sensors=SENSORS, bad_lidar={5}), out, progress=False,
                                            on_error="mark", engine="dask", workers=2, echo=lines.append))
    assert any("local cluster of 2 worker" in line and "dashboard" in line for line in lines)
    got = store_bytes(out)
    assert sorted(got) == sorted(reference)
    assert [k for k in reference if got[k] != reference[k]] == []


@pytest.fixture(scope="module")
def reference24(tmp_path_factory):
    """Built before the cluster starts: forking next to a running cluster's event loop is not supported."""
    out = tmp_path_factory.mktemp("ref24") / "ref.zarr"
    run_preprocess(SMALL, PreprocessRequest(toy_spec(24, sensors=SENSORS), out, progress=False))
    return store_bytes(out)


@pytest.fixture(scope="module")
def cluster(reference24):
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=50) as running:
        yield running


@pytest.mark.slow
def test_bad_input_on_dask_fails_with_the_usual_message(cluster, tmp_path):
    with pytest.raises(InputError, match="toy/6.bin, frame 6: toy failure"):
        run_preprocess(SMALL, PreprocessRequest(toy_spec(10, bad={6}), tmp_path / "s.zarr", progress=False,
                                                engine="dask", dask_address=cluster.scheduler_address,
                                                echo=lambda line: None))
    with pytest.raises(StoreError, match="incomplete"):
        open_store(tmp_path / "s.zarr")


@pytest.mark.slow
def test_killed_dask_worker_block_is_redone(reference24, cluster, tmp_path):

    log = tmp_path / "reads.log"
    out = tmp_path / "killed.zarr"
    # the worker reading frame 10 (mid-way through a block) is SIGKILLed once; Dask reruns its block elsewhere
    spec = toy_spec(24, sensors=SENSORS, log=str(log), die_once=(10, str(tmp_path / "died")))
    run_preprocess(SMALL, PreprocessRequest(spec, out, progress=False, engine="dask",
                                            dask_address=cluster.scheduler_address, echo=lambda line: None))
    assert (tmp_path / "died").exists()
    reads = log.read_text().splitlines()
    assert len(reads) > len(set(reads)), "no frame was read twice: the killed worker's block was not redone"
    a, b = reference24, store_bytes(out)
    assert sorted(a) == sorted(b) and [k for k in a if a[k] != b[k]] == []


@pytest.mark.slow
def test_a_block_the_cluster_forgot_is_resubmitted(reference24, cluster, tmp_path, monkeypatch):
    from distributed import Client

    submit, cancelled, said = Client.submit, [], []

    def submit_then_lose_the_first(self, *args, **kwargs):
        fut = submit(self, *args, **kwargs)
        if not cancelled:              # as when a killed worker takes the last copy of the block's input
            fut.cancel()
            cancelled.append(fut.key)
        return fut

    monkeypatch.setattr(Client, "submit", submit_then_lose_the_first)
    out = tmp_path / "lost.zarr"
    run_preprocess(SMALL, PreprocessRequest(toy_spec(24, sensors=SENSORS), out, progress=False, engine="dask",
                                            dask_address=cluster.scheduler_address, echo=said.append))
    assert cancelled and any("was lost with a worker; resubmitted" in line for line in said), said
    a, b = reference24, store_bytes(out)
    assert sorted(a) == sorted(b) and [k for k in a if a[k] != b[k]] == []


def test_cli_engine_options_are_checked(tmp_path, capsys):
    from admbench.cli.main import main

    code = main(["preprocess", "kitti", str(tmp_path), "-o", str(tmp_path / "s.zarr"), "--engine", "spark"])
    assert code == 2 and "--engine must be one of local, dask, got 'spark'" in capsys.readouterr().err
    code = main(["preprocess", "kitti", str(tmp_path), "-o", str(tmp_path / "s.zarr"),
                 "--dask-address", "tcp://127.0.0.1:1"])
    assert code == 2 and "--dask-address needs --engine dask" in capsys.readouterr().err
    assert not (tmp_path / "s.zarr").exists()


@pytest.mark.slow
def test_a_dask_scheduler_and_workers_started_from_the_command_line_give_identical_bytes(reference, tmp_path):
    """The deployment users run (`dask scheduler` + `dask worker` programs), reached only by its address."""
    from tests.dask_deployment import dask_deployment

    lines = []
    out = tmp_path / "deployed.zarr"
    with dask_deployment(workers=2) as address:
        run_preprocess(SMALL, PreprocessRequest(toy_spec(18, sensors=SENSORS, bad_lidar={5}), out, progress=False,
                                                on_error="mark", engine="dask", dask_address=address,
                                                echo=lines.append))
    assert any(f"joined {address} (2 workers)" in line for line in lines)
    got = store_bytes(out)
    assert sorted(got) == sorted(reference)
    assert [k for k in reference if got[k] != reference[k]] == []


@pytest.mark.slow
def test_blocks_run_locally_while_a_slow_local_cluster_starts_and_the_bytes_are_the_same(reference, tmp_path,
                                                                                          monkeypatch):
    import time as time_module

    from admbench.preprocess.engine import dask_cluster as dask_engine

    start_cluster = dask_engine.dask_client

    def slow_start(*args, **kwargs):
        time_module.sleep(3.0)   # a loaded machine: the cluster takes a while
        return start_cluster(*args, **kwargs)

    monkeypatch.setattr(dask_engine, "dask_client", slow_start)
    lines = []
    out = tmp_path / "overlap.zarr"
    run_preprocess(SMALL, PreprocessRequest(toy_spec(18, sensors=SENSORS, bad_lidar={5}), out, progress=False,
                                            on_error="mark", engine="dask", workers=2, echo=lines.append))
    ran_here = [line for line in lines if "ran in local processes while the cluster started" in line]
    assert ran_here, lines
    got = store_bytes(out)
    assert sorted(got) == sorted(reference)
    assert [k for k in reference if got[k] != reference[k]] == []
