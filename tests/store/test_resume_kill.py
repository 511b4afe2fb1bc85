"""SIGKILL in the middle of a run, resume, and compare with an uninterrupted run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
from admbench.store import open_store
from tests.store.helpers import SMALL, toy_spec

REPO = Path(__file__).resolve().parents[2]
SCRIPT = """
import sys
sys.path.insert(0, {repo!r})
from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
from tests.store.helpers import SMALL, toy_spec
run_preprocess(SMALL, PreprocessRequest(toy_spec(24, sensors=("lidar", "imu", "rgb"), delay={delay}), sys.argv[1],
                                        progress=False, workers={workers}))
"""


def _frames_done(out: Path) -> int:
    try:
        progress = json.loads((out / "admbench_progress.json").read_text())
    except (OSError, ValueError):
        return 0
    return progress["sequences"].get("a", {}).get("frames_done", 0)


def test_sigkill_then_resume_gives_identical_arrays(tmp_path):
    out = tmp_path / "killed.zarr"
    script = tmp_path / "run.py"
    script.write_text(SCRIPT.format(repo=str(REPO), delay=0.05, workers=2))
    proc = subprocess.Popen([sys.executable, str(script), str(out)], start_new_session=True)
    deadline = time.time() + 60
    while _frames_done(out) < 8 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = _frames_done(out)
    assert 8 <= done < 24, f"kill came too late or too early ({done} frames done)"
    summary = run_preprocess(SMALL, PreprocessRequest(toy_spec(24, sensors=("lidar", "imu", "rgb")), out,
                                                      progress=False))
    assert summary.resumed_frames == done
    ref = tmp_path / "ref.zarr"
    run_preprocess(SMALL, PreprocessRequest(toy_spec(24, sensors=("lidar", "imu", "rgb")), ref, progress=False))
    a, b = open_store(out), open_store(ref)
    assert a.sequences() == b.sequences()
    for seq in a.sequences():
        assert sorted(a[seq].arrays) == sorted(b[seq].arrays)
        for name in a[seq].arrays:
            assert np.array_equal(a.read(seq, name), b.read(seq, name)), (seq, name)
        assert a[seq].attrs == b[seq].attrs
    assert a.statistics == b.statistics
    assert {k: v for k, v in a.attrs.items()} == {k: v for k, v in b.attrs.items()}
