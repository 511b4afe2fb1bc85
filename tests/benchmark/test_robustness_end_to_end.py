"""`admbench benchmark robustness` end to end on tiny synthetic KITTI (the project's synth, preprocess and
training): the table's structure, resuming without recomputing, and that a condition changes exactly the
methods that read the degraded sensor."""

from __future__ import annotations

import json

import numpy as np
import pytest

from admbench.cli.main import main

pytestmark = pytest.mark.slow

FRAMES = 30
CONDS = "lidar-dropout,imu-noise"


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """A 30-frame synthetic KITTI store (LiDAR 16x128, IMU) and a 1-epoch LIO run on it."""
    from admbench.config import load_sections
    from admbench.synth import generate_kitti
    from admbench.train.request import TrainingRequest
    from admbench.train.run import run_training
    from tests.train.test_trainer import SMALL

    base = tmp_path_factory.mktemp("bench")
    raw = base / "synth"
    generate_kitti(raw, sequences=("00",), frames=FRAMES, seed=8, image_size=(160, 48), lidar_beams=16,
                   lidar_columns=256, shadows=False, workers=1)
    store = base / "kitti.zarr"
    assert main(["preprocess", "kitti", str(raw / "odometry" / "dataset"), "--raw", str(raw / "raw"),
                 "--sensors", "lidar,imu", "-o", str(store), "--no-progress", "-j", "1",
                 "--lidar-height", "16", "--lidar-width", "128"]) == 0
    cfg = load_sections("tiny", SMALL + ["train.epochs=1", "model.sensors=LIO", "train.logger=none",
                                     "train.stride=4"])
    run_training(cfg, TrainingRequest(base / "runs" / "lio", stores=[store], progress=False))
    return base, store, base / "runs" / "lio"


def _bench(store, run, out, *extra) -> int:
    return main(["benchmark", "robustness", "--store", str(store), "--runs", str(run), "-o", str(out),
                 "--methods", "adm-fusion,kiss-icp", "--conditions", CONDS, *extra])


def _pooled(report, method, cell):
    return report["cells"][method][cell]["ate"]["mean"]


def test_table_resume_and_which_methods_a_condition_moves(setup, capsys):
    base, store, run = setup
    out = base / "bench"
    assert _bench(store, run, out) == 0
    first = capsys.readouterr().out
    report = json.loads((out / "robustness.json").read_text())
    adm, kiss = report["methods"]
    assert kiss == "kiss-icp" and adm.startswith("adm-") and report["conditions"] == ["clean", *CONDS.split(",")]
    assert set(report["cells"][adm]) == {"clean/-", "lidar-dropout/moderate", "imu-noise/moderate"}
    assert set(report["cells"][kiss]) == {"clean/-", "lidar-dropout/moderate"}
    assert report["status"][kiss] == {"imu-noise": "n/a (no IMU)"} and report["status"][adm] == {}
    # the degraded sensor's user moves, and only it
    assert _pooled(report, adm, "imu-noise/moderate") != _pooled(report, adm, "clean/-")
    assert _pooled(report, adm, "lidar-dropout/moderate") != _pooled(report, adm, "clean/-")
    assert _pooled(report, kiss, "lidar-dropout/moderate") != _pooled(report, kiss, "clean/-")
    weights = report["cells"][adm]["clean/-"]["router_weights"]
    assert set(weights) == {"translation", "rotation"} and set(weights["rotation"]) == {"lidar", "imu"}
    assert report["summary"]["ate"][kiss]["mCE"] == pytest.approx(1.0)     # the reference against itself
    assert report["summary"]["ate"][kiss]["rr"]["imu-noise"] is None       # not tested there: n/a, not a free 1
    assert report["summary"]["ate"][kiss]["mRR_n"] == 1                    # its mean is over lidar-dropout only
    md = (out / "robustness.md").read_text()
    assert "| KISS-ICP |" in md and "n/a (no IMU)" in md and "Router weights of ADM-Fusion LIO" in md
    rows = (out / "robustness.csv").read_text().strip().splitlines()
    assert len(rows) == 3 and "ate[lidar-dropout]" in rows[0]
    assert (out / "robustness.tex").read_text().count(r"\\") >= 3 and (out / "robustness_heatmap.png").stat().st_size
    assert "[5/5]" in first
    # a rerun recomputes nothing
    cells = sorted((out / "cells").rglob("*.json"))
    assert len(cells) == 5
    stamps = [c.stat().st_mtime_ns for c in cells]
    assert _bench(store, run, out) == 0
    again = capsys.readouterr().out
    assert again.count("finished earlier, kept") == 5
    assert [c.stat().st_mtime_ns for c in cells] == stamps
    assert json.loads((out / "robustness.json").read_text())["cells"] == report["cells"]


def test_kiss_icp_really_ignores_a_condition_on_another_sensor(setup):
    """The plan's "n/a (no IMU)" is true: KISS-ICP's trajectory under imu-noise is its clean one (not so under
    LiDAR dropout)."""
    from admbench.benchmark.methods import Job, KissIcpImages

    _, store, _ = setup
    clean = KissIcpImages().predict(Job(store, ["00"], "clean", "-", 0), "-").poses["00"]
    noisy = KissIcpImages().predict(Job(store, ["00"], "imu-noise", "heavy", 0), "-").poses["00"]
    dropped = KissIcpImages().predict(Job(store, ["00"], "lidar-dropout", "heavy", 0), "-").poses["00"]
    np.testing.assert_allclose(clean, noisy, rtol=0, atol=1e-9)   # KISS-ICP's threads round alike to ~1e-15
    assert np.abs(clean - dropped).max() > 1e-3


def test_an_interrupted_run_leaves_no_table_and_no_partial_cell(setup, monkeypatch, capsys):
    from admbench.benchmark import methods

    base, store, run = setup
    out = base / "interrupted"

    def fail(self, job, replicate):
        raise KeyboardInterrupt

    monkeypatch.setattr(methods.KissIcpImages, "predict", fail)
    assert _bench(store, run, out) != 0
    assert not (out / "robustness.json").exists() and not (out / "robustness.md").exists()
    done = sorted(p.relative_to(out / "cells").as_posix() for p in (out / "cells").rglob("*"))
    assert all(not p.startswith("kiss-icp") for p in done), done       # no half-written KISS-ICP cell
    assert not [p for p in done if p.endswith(".tmp") or ".scratch-" in p], done
    monkeypatch.undo()
    assert _bench(store, run, out) == 0
    assert "finished earlier, kept" in capsys.readouterr().out      # the model's cells done before the stop


def test_bad_inputs_are_one_line_errors(setup, tmp_path, capsys):
    _, store, run = setup
    capsys.readouterr()

    def error(*args) -> str:
        assert main(["benchmark", "robustness", *args]) == 2
        err = capsys.readouterr().err.strip()
        assert "Traceback" not in err
        return err

    assert "no-such.zarr: no such store" in error("--store", str(tmp_path / "no-such.zarr"), "-o", str(tmp_path / "o"))
    assert "not an admbench training run" in error("--store", str(store), "--runs", str(tmp_path), "-o",
                                                    str(tmp_path / "o"))
    assert "unknown condition 'fog'" in error("--store", str(store), "-o", str(tmp_path / "o"), "--conditions", "fog")
    assert "unknown severity 'worst'" in error("--store", str(store), "-o", str(tmp_path / "o"), "--severities",
                                               "worst")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    assert "not an admbench" in error("--store", str(store), "-o", str(mine), "--methods", "zero-motion")
    assert "not an admbench" in error("--store", str(store), "-o", str(mine), "--methods", "zero-motion",
                                      "--overwrite")
    assert (mine / "notes.txt").read_text() == "keep me"


def test_a_scene_condition_reads_its_own_store_once_for_every_method(setup, tmp_path, capsys):
    """`--scene tunnel=STORE`: the same drive through the tunnel, one cell per method (no severities), scored
    against the scene store's own ground truth; a scene store without the sequence is refused."""
    from admbench.synth import generate_kitti
    from admbench.synth.world import WorldOptions

    base, store, run = setup
    raw = tmp_path / "tunnel"
    generate_kitti(raw, sequences=("00",), frames=FRAMES, seed=8, image_size=(160, 48), lidar_beams=16,
                   lidar_columns=256, shadows=False, workers=1, world=WorldOptions(scene="tunnel"))
    tunnel = tmp_path / "tunnel.zarr"
    assert main(["preprocess", "kitti", str(raw / "odometry" / "dataset"), "--raw", str(raw / "raw"),
                 "--sensors", "lidar,imu", "-o", str(tunnel), "--no-progress", "-j", "1",
                 "--lidar-height", "16", "--lidar-width", "128"]) == 0
    out = tmp_path / "bench"
    assert _bench(store, run, out, "--scene", f"tunnel={tunnel}", "--severities", "light,moderate") == 0
    report = json.loads((out / "robustness.json").read_text())
    adm, kiss = report["methods"]
    assert report["conditions"] == ["clean", "lidar-dropout", "imu-noise", "tunnel"]
    assert report["scenes"] == {"tunnel": str(tunnel)}
    for m in (adm, kiss):
        assert "tunnel/-" in report["cells"][m] and not any(k.startswith("tunnel/l") for k in report["cells"][m])
        assert _pooled(report, m, "tunnel/-") != _pooled(report, m, "clean/-")
        assert report["summary"]["ate"][m]["rr"]["tunnel"] is not None
    cell = json.loads(next((out / "cells" / kiss / "tunnel").rglob("*.json")).read_text())
    assert cell["frames"] == FRAMES
    assert "tunnel" in (out / "robustness.md").read_text().split("## ATE*")[1].splitlines()[2]
    capsys.readouterr()
    assert main(["benchmark", "robustness", "--store", str(store), "-o", str(tmp_path / "o"), "--methods",
                 "zero-motion", "--scene", f"tunnel={tmp_path / 'none.zarr'}"]) == 2
    assert "no such store" in capsys.readouterr().err


def test_workers_compute_the_same_cells(setup, capsys):
    base, store, run = setup
    one, two = base / "one", base / "two"
    for out, workers in ((one, "1"), (two, "2")):
        assert main(["benchmark", "robustness", "--store", str(store), "--runs", str(run), "-o", str(out),
                     "--methods", "adm-fusion", "--conditions", "imu-bias", "--workers", workers]) == 0
    a, b = (json.loads((o / "robustness.json").read_text()) for o in (one, two))
    (m,) = a["methods"]
    assert set(a["cells"][m]) == set(b["cells"][m]) == {"clean/-", "imu-bias/moderate"}
    for cell in a["cells"][m]:
        assert b["cells"][m][cell]["ate"]["mean"] == pytest.approx(a["cells"][m][cell]["ate"]["mean"], rel=1e-6)


def test_the_dask_engine_computes_the_same_cells(setup, capsys):
    """Cells as tasks of a Dask LocalCluster (the preprocessing's cluster): the records equal the local engine's."""
    pytest.importorskip("distributed")
    base, store, run = setup
    here, dask = base / "here", base / "dask"
    common = ["--store", str(store), "--runs", str(run), "--methods", "adm-fusion,kiss-icp", "--conditions",
              "lidar-dropout"]
    assert main(["benchmark", "robustness", *common, "-o", str(here)]) == 0
    assert main(["benchmark", "robustness", *common, "-o", str(dask), "--engine", "dask", "--workers", "1"]) == 0
    assert "dask: local cluster of 1 worker process(es)" in capsys.readouterr().out
    a, b = (json.loads((o / "robustness.json").read_text()) for o in (here, dask))
    assert a["methods"] == b["methods"] and len(a["methods"]) == 2
    for m in a["methods"]:
        assert set(a["cells"][m]) == set(b["cells"][m]) == {"clean/-", "lidar-dropout/moderate"}
        for cell in a["cells"][m]:
            mine, theirs = a["cells"][m][cell]["ate"]["mean"], b["cells"][m][cell]["ate"]["mean"]
            assert theirs == pytest.approx(mine, rel=1e-9)   # another process's torch threads: equal to rounding
            assert b["cells"][m][cell]["t_rel"]["mean"] == a["cells"][m][cell]["t_rel"]["mean"] is None  # 30 frames
    assert sorted(p.relative_to(dask) for p in (dask / "cells").rglob("*.json")) == \
        sorted(p.relative_to(here) for p in (here / "cells").rglob("*.json"))


def test_dask_address_without_the_dask_engine_is_refused(setup, tmp_path, capsys):
    base, store, run = setup
    assert main(["benchmark", "robustness", "--store", str(store), "--runs", str(run), "-o", str(tmp_path / "o"),
                 "--methods", "kiss-icp", "--dask-address", "tcp://127.0.0.1:1"]) == 2
    assert "--dask-address needs --engine dask" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_the_imu_reference_row_reads_the_degraded_imu_only(setup, capsys):
    """The IMU strapdown row: moved by an IMU condition, n/a under a LiDAR one (it reads no LiDAR)."""
    base, store, _ = setup
    out = base / "bench_imu"
    assert main(["benchmark", "robustness", "--store", str(store), "-o", str(out), "--methods", "imu-strapdown",
                 "--conditions", CONDS]) == 0
    report = json.loads((out / "robustness.json").read_text())
    (imu,) = report["methods"]
    assert imu == "imu-strapdown" and set(report["cells"][imu]) == {"clean/-", "imu-noise/moderate"}
    assert report["status"][imu] == {"lidar-dropout": "n/a (no LiDAR)"}
    assert _pooled(report, imu, "imu-noise/moderate") != _pooled(report, imu, "clean/-")
    assert "| IMU strapdown (ground-truth start) |" in (out / "robustness.md").read_text()


def test_one_writer_per_benchmark_folder(setup, capsys):
    """A folder another live run holds is refused, and so is --overwrite of it; nothing of it is removed."""
    import os
    import socket

    base, store, _ = setup
    out = base / "bench_locked"
    args = ["benchmark", "robustness", "--store", str(store), "-o", str(out), "--methods", "imu-strapdown",
            "--conditions", CONDS]
    assert main(args) == 0
    capsys.readouterr()
    assert not (out / "admbench.lock").exists()   # released when done
    cells = sorted(p.relative_to(out) for p in (out / "cells").rglob("*.json"))
    holder = {"pid": os.getppid(), "host": socket.gethostname(), "started": "now"}   # a live process, not this one
    (out / "admbench.lock").write_text(json.dumps(holder))
    for extra in ([], ["--overwrite"]):
        assert main([*args, *extra]) == 2
        err = capsys.readouterr().err
        assert "another benchmark run is writing this benchmark folder" in err and f"pid {os.getppid()}" in err, err
    assert sorted(p.relative_to(out) for p in (out / "cells").rglob("*.json")) == cells
    assert (out / "robustness.json").is_file()
    (out / "admbench.lock").unlink()


@pytest.mark.parametrize("target,engine", [("group", "local"), ("parent", "local"), ("parent", "dask"),
                                           ("group", "dask")])
def test_ctrl_c_stops_every_worker_within_seconds_and_the_rerun_resumes(setup, tmp_path, target, engine):
    """SIGINT with -j 2 (forked workers, or a Dask LocalCluster of 2), to the process group (Ctrl-C in a terminal)
    or to the parent alone: exit 130 within seconds, the finished cells kept, no scratch or temporary left; the
    same command computes only the rest."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    from tests.terminal import sigint_state, start_job

    _, store, _ = setup
    out = tmp_path / "bench"
    cmd = [sys.executable, "-m", "admbench.cli.main", "benchmark", "robustness", "--store", str(store), "-o",
           str(out), "--methods", "kiss-icp,gyro-scan", "--conditions", "lidar-dropout,lidar-noise,imu-noise",
           "-j", "2", "--engine", engine]
    proc = start_job(cmd, cwd=Path(__file__).resolve().parents[2], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                     text=True)
    deadline = time.monotonic() + 300
    cells = out / "cells"
    while time.monotonic() < deadline and proc.poll() is None:
        if cells.is_dir() and any(not p.name.startswith(".") for p in cells.rglob("*.json")):
            break    # a first cell is written: the others are queued or in flight
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    sent = time.monotonic()
    if target == "group":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        os.kill(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    stopped = time.monotonic() - sent
    print(f"SIGINT to the {target} ({engine}): stopped in {stopped:.2f} s")
    assert proc.returncode == 130, f"{err}\n{sigint_state()}"
    assert stopped < 10, stopped   # measured 0.20-0.22 s (group, parent) with cells in flight, -j 2
    assert "Traceback" not in err, err
    kept = sorted(p for p in cells.rglob("*.json") if not p.name.startswith("."))
    assert kept and not list(cells.glob(".scratch-*")) and not list(cells.rglob(".*.tmp"))
    rerun = subprocess.run(cmd, cwd=Path(__file__).resolve().parents[2], capture_output=True, text=True,
                           timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    assert rerun.stdout.count("finished earlier, kept") >= len(kept), rerun.stdout


def test_inputs_of_another_dataset_are_refused_before_any_cell(setup, tmp_path, capsys):
    """A KITTI model on a CARLA-Loc store, a CARLA-Loc prior for a KITTI store, raw scans for a CARLA-Loc store:
    each one line before the first cell, and no output folder."""
    from tests.train.fake_store import make_fake_store

    _, store, run = setup
    carla = make_fake_store(tmp_path / "carla.zarr", {"00": "test"}, frames=12, dataset="carla-loc")
    cases = [
        (["--store", str(carla), "--runs", str(run), "--methods", "adm-fusion"], "was trained on kitti data"),
        (["--store", str(store), "--prior-store", str(carla), "--methods", "constant-velocity"],
         "a carla-loc store"),
        (["--store", str(carla), "--raw", str(tmp_path), "--methods", "kiss-icp-raw"], "wired for KITTI stores"),
    ]
    for i, (args, words) in enumerate(cases):
        out = tmp_path / f"out{i}"
        assert main(["benchmark", "robustness", *args, "-o", str(out), "--conditions", "imu-noise"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err
        assert not out.exists()


def test_condition_seeds_are_a_dimension_of_the_table(setup, tmp_path):
    """--condition-seeds 0-2: each degraded cell once per seed (the dropped points drawn anew), the clean one once;
    the table's mean ± std and n run over them."""
    _, store, _ = setup
    out = tmp_path / "seeds"
    args = ["benchmark", "robustness", "--store", str(store), "-o", str(out), "--methods", "kiss-icp",
            "--conditions", "lidar-dropout,lidar-range", "--condition-seeds", "0-2"]
    assert main(args) == 0
    report = json.loads((out / "robustness.json").read_text())
    assert report["condition_seeds"] == [0, 1, 2]
    cells = sorted(p.relative_to(out / "cells" / "kiss-icp").as_posix()
                   for p in (out / "cells" / "kiss-icp").rglob("*.json"))
    assert cells == ["clean/-/-.json", "lidar-dropout/moderate/--cs0.json", "lidar-dropout/moderate/--cs1.json",
                     "lidar-dropout/moderate/--cs2.json", "lidar-range/moderate/--cs0.json"]
    # fog draws nothing: one cell, not three copies of one value (which would shrink its std and inflate its n)
    assert report["cells"]["kiss-icp"]["lidar-range/moderate"]["ate"]["n"] == 1
    dropped = report["cells"]["kiss-icp"]["lidar-dropout/moderate"]["ate"]
    per_seed = [json.loads((out / "cells" / "kiss-icp" / "lidar-dropout" / "moderate" / f"--cs{s}.json")
                           .read_text())["metrics"]["pooled"]["ate_aligned_m"] for s in range(3)]
    assert dropped["n"] == 3 and len(set(per_seed)) == 3                      # three draws, three results
    assert dropped["mean"] == pytest.approx(np.mean(per_seed), rel=1e-12)
    assert report["cells"]["kiss-icp"]["clean/-"]["ate"]["n"] == 1
    assert "condition seed(s) 0, 1, 2" in (out / "robustness.md").read_text()
