"""Ctrl-C during a multi-process preprocess: exit 130, one line, no worker tracebacks, and the same command resumes
to a complete store. --workers is capped the same way for both engines."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from admbench.cli.main import main
from admbench.cpus import usable_cpus
from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
from admbench.store import check_store, open_store
from tests.store.helpers import SMALL, toy_spec

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["local", "dask"])
def test_sigint_mid_run_exits_130_quietly_and_the_rerun_resumes(tmp_path, engine):
    """With the Dask engine the signal comes once the LocalCluster runs blocks: its worker processes get it too."""
    import threading

    frames = 60 if engine == "local" else 240   # the cluster takes seconds to start; blocks must be left for it
    raw = tmp_path / "synth"
    assert main(["synth", "kitti", "-o", str(raw), "--frames", str(frames), "--seed", "6", "--image-size", "64x20",
                 "--lidar-beams", "8", "--lidar-columns", "128", "--workers", "1", "--no-progress"]) == 0
    out = tmp_path / "s.zarr"
    cmd = [sys.executable, "-m", "admbench.cli.main", "preprocess", "kitti", str(raw / "odometry" / "dataset"),
           "--raw", str(raw / "raw"), "-o", str(out), "--no-progress", "-j", "2", "--shard-frames", "1",
           "--engine", engine,
           "--lidar-height", "16", "--lidar-width", "128", "--rgb-height", "8", "--rgb-width", "16"]
    # Its own process group, signalled as a whole: what Ctrl-C in a terminal does (the workers get SIGINT too).
    from tests.terminal import sigint_state, start_job

    proc = start_job(cmd, cwd=REPO, stderr=subprocess.PIPE, text=True)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stderr), daemon=True)
    reader.start()
    journal = out / "admbench_progress.json"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            started = engine == "local" or any("dask: local cluster" in line for line in lines)
            if started and sum(s["frames_done"] for s in json.loads(journal.read_text())["sequences"].values()) >= 2:
                break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.02)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    time.sleep(0.3 if engine == "dask" else 0)    # the cluster's workers are computing blocks
    os.killpg(proc.pid, signal.SIGINT)
    proc.wait(timeout=120)
    reader.join(timeout=10)
    err = "".join(lines)
    assert proc.returncode == 130, f"{err}\n{sigint_state()}"
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    said = [line for line in err.strip().splitlines() if not line.startswith("dask: ")]
    assert said == ["interrupted; rerun the same command to resume"], err
    assert json.loads((out / "zarr.json").read_text())["attributes"]["complete"] is False
    rerun = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    assert "resumed" in rerun.stdout and check_store(out) == []
    assert open_store(out).complete


def test_local_workers_beyond_the_cores_are_capped_with_a_notice(tmp_path):
    lines: list[str] = []
    run_preprocess(SMALL, PreprocessRequest(toy_spec(8), tmp_path / "s.zarr", workers=1000, progress=False,
                                            echo=lines.append))
    assert check_store(tmp_path / "s.zarr") == []
    notices = [line for line in lines if "--workers 1000" in line]
    assert notices == [f"notice: --workers 1000 is more than the {usable_cpus()} usable CPU core(s); using "
                       f"{usable_cpus()} worker process(es)"], lines


def test_dask_local_cluster_gets_the_same_cap(tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    started: list[int] = []

    class Stop(Exception):
        pass

    class FakeCluster:
        def __init__(self, n_workers, **kwargs):
            started.append(n_workers)
            raise Stop

    monkeypatch.setattr(distributed, "LocalCluster", FakeCluster)
    lines: list[str] = []
    with pytest.raises(Stop):
        run_preprocess(SMALL, PreprocessRequest(toy_spec(8), tmp_path / "s.zarr", workers=1000, progress=False,
                                                engine="dask", echo=lines.append))
    assert started and started[0] <= usable_cpus(), started
    assert any("--workers 1000 is more than" in line for line in lines), lines


def test_workers_option_help_documents_the_cap():
    done = subprocess.run([sys.executable, "-m", "admbench.cli.main", "preprocess", "kitti", "--help"], cwd=REPO,
                          capture_output=True, text=True, env={**os.environ, "COLUMNS": "300"}, timeout=120)
    text = " ".join(done.stdout.split())
    assert "at most one per usable CPU core" in text, done.stdout
