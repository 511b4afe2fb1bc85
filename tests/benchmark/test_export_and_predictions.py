"""`admbench benchmark export` writes each condition as a KITTI odometry dataset that KITTI tools read, and
`benchmark robustness --predictions` scores the trajectories such a tool writes as one more row: KISS-ICP's own
`kiss_icp_pipeline` (its generic loader, no KITTI scan correction) on an exported condition finds the poses of
the built-in KISS-ICP cell, and its row's numbers equal that cell's."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from admbench.cli.main import main

pytestmark = pytest.mark.slow

FRAMES = 24


@pytest.fixture(scope="module")
def store(tmp_path_factory) -> Path:
    """A 24-frame synthetic KITTI store (LiDAR 16x128, camera, IMU) preprocessed by the project."""
    from admbench.synth import generate_kitti

    base = tmp_path_factory.mktemp("export")
    raw = base / "synth"
    generate_kitti(raw, sequences=("00",), frames=FRAMES, seed=4, image_size=(160, 48), lidar_beams=16,
                   lidar_columns=256, shadows=False, workers=1)
    out = base / "kitti.zarr"
    assert main(["preprocess", "kitti", str(raw / "odometry" / "dataset"), "--raw", str(raw / "raw"),
                 "-o", str(out), "--no-progress", "-j", "1", "--lidar-height", "16", "--lidar-width", "128",
                 "--rgb-height", "24", "--rgb-width", "80"]) == 0
    return out


@pytest.fixture(scope="module")
def exported(store, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("exp") / "export"
    assert main(["benchmark", "export", "--store", str(store), "-o", str(out), "--conditions",
                 "lidar-dropout,lidar-outage,camera-missing", "--condition-seeds", "0,1", "-q"]) == 0
    return out


def _pipeline_poses(velodyne: Path, work: Path) -> np.ndarray:
    """`kiss_icp_pipeline` on a velodyne folder (generic loader: .bin as KITTI x, y, z, i), its LiDAR poses."""
    work.mkdir(parents=True, exist_ok=True)
    exe = Path(sys.executable).with_name("kiss_icp_pipeline")
    subprocess.run([str(exe), str(velodyne)], cwd=work, check=True, capture_output=True, timeout=300)
    (found,) = list((work / "results").glob("2*/velodyne_poses_kitti.txt"))
    rows = np.loadtxt(found).reshape(-1, 3, 4)
    poses = np.tile(np.eye(4), (len(rows), 1, 1))
    poses[:, :3, :] = rows
    return poses


def _calib_tr(calib: Path) -> np.ndarray:
    """The exported Tr (velodyne -> cam0), read by the KITTI reader's own parser (which also checks P0-P3)."""
    from admbench.preprocess.readers.kitti import read_calib

    t = np.eye(4)
    t[:3] = read_calib(calib)["Tr"]
    return t


def test_the_export_is_a_kitti_dataset_that_pykitti_reads(store, exported):
    import pykitti

    from admbench.store import open_store

    index = json.loads((exported / "export.json").read_text())
    assert set(index["folders"]) == {"clean", *(f"{c}/moderate/cs{s}" for c in ("lidar-dropout", "lidar-outage",
                                                                               "camera-missing") for s in (0, 1))}
    view = open_store(store)["00"]
    clean = pykitti.odometry(str(exported / "clean" / "dataset"), "00")
    assert len(clean.timestamps) == FRAMES
    np.testing.assert_allclose(np.asarray(clean.poses), view.read("pose"), atol=1e-9)
    first = clean.get_velo(0)
    assert first.shape[1] == 4 and len(first) > 500
    np.testing.assert_allclose(clean.calib.T_cam0_velo, view.attrs["T_cam0_velo"], atol=1e-9)
    assert np.asarray(clean.get_cam2(3)).shape == (24, 80, 3)
    # the stored image, rounded: the exported PNG of the clean data is the store's frame
    np.testing.assert_array_equal(np.asarray(clean.get_cam2(3)).transpose(2, 0, 1), view.read("rgb", 3, 4)[0])
    # a condition changes the scans, and each condition seed draws anew
    d0 = pykitti.odometry(str(exported / "lidar-dropout/moderate/cs0/dataset"), "00").get_velo(5)
    d1 = pykitti.odometry(str(exported / "lidar-dropout/moderate/cs1/dataset"), "00").get_velo(5)
    assert len(d0) < 0.6 * len(clean.get_velo(5)) and not np.array_equal(d0, d1)
    # an outage leaves empty scans (listed), a missing camera frame has no image (listed)
    outage = index["folders"]["lidar-outage/moderate/cs0"]["sequences"]["00"]["lidar_empty_frames"]
    assert outage and all((exported / "lidar-outage/moderate/cs0/dataset/sequences/00/velodyne" /
                           f"{k:06d}.bin").stat().st_size == 0 for k in outage)
    missing = index["folders"]["camera-missing/moderate/cs0"]["sequences"]["00"]["rgb_missing_frames"]
    images = exported / "camera-missing/moderate/cs0/dataset/sequences/00/image_2"
    assert missing and all(not (images / f"{k:06d}.png").exists() for k in missing)
    assert len(list(images.glob("*.png"))) == FRAMES - len(missing)
    imu = np.loadtxt(exported / "clean" / "dataset" / "sequences" / "00" / "imu.txt")
    assert imu.shape[1] == 8 and len(imu) == 16 * int(view.read("imu_valid").sum())


def test_kiss_icp_pipeline_on_an_export_equals_the_built_in_cell_and_enters_the_table(store, exported, tmp_path):
    from admbench.baseline.kiss import to_body_frame
    from admbench.benchmark.kiss_images import kiss_on_images
    from admbench.benchmark.method_base import Job
    from admbench.eval.trajectory_io import write_kitti

    preds = tmp_path / "pipeline"
    for rel in ("clean", "lidar-dropout/moderate/cs0", "lidar-dropout/moderate/cs1", "lidar-outage/moderate/cs0",
                "lidar-outage/moderate/cs1"):
        seq = exported / rel / "dataset" / "sequences" / "00"
        lidar = _pipeline_poses(seq / "velodyne", tmp_path / "work" / rel)
        gt0 = np.loadtxt(exported / rel / "dataset" / "poses" / "00.txt")[0].reshape(3, 4)
        first = np.eye(4)
        first[:3] = gt0
        (preds / rel).mkdir(parents=True, exist_ok=True)
        write_kitti(preds / rel / "00.txt", to_body_frame(lidar, _calib_tr(seq / "calib.txt"), first))
    built_in, _ = kiss_on_images(Job(store, ["00"], "lidar-dropout", "moderate", 1), "00")
    external = np.loadtxt(preds / "lidar-dropout/moderate/cs1/00.txt").reshape(-1, 3, 4)
    np.testing.assert_allclose(external, built_in[:, :3, :], atol=1e-6)

    out = tmp_path / "bench"
    assert main(["benchmark", "robustness", "--store", str(store), "-o", str(out), "--methods", "kiss-icp",
                 "--conditions", "lidar-dropout,lidar-outage,imu-noise", "--condition-seeds", "0,1",
                 "--predictions", f"kiss-pipeline:LO={preds}", "-q"]) == 0
    report = json.loads((out / "robustness.json").read_text())
    assert report["methods"] == ["kiss-icp", "ext-kiss-pipeline"]
    ours, theirs = report["cells"]["kiss-icp"], report["cells"]["ext-kiss-pipeline"]
    for cell in ("clean/-", "lidar-dropout/moderate", "lidar-outage/moderate"):
        assert theirs[cell]["t_rel"]["n"] == ours[cell]["t_rel"]["n"]
        assert theirs[cell]["ate"]["mean"] == pytest.approx(ours[cell]["ate"]["mean"], abs=1e-6)
    assert report["status"]["ext-kiss-pipeline"]["imu-noise"].startswith("n/a")
    assert report["summary"]["ate"]["ext-kiss-pipeline"]["mRR"] == pytest.approx(
        report["summary"]["ate"]["kiss-icp"]["mRR"], abs=1e-6)
    assert report["summary"]["ate"]["ext-kiss-pipeline"]["mRR_n"] == 2
    assert "kiss-pipeline" in (out / "robustness.md").read_text()


def test_a_missing_trajectory_is_named_before_any_cell(store, exported, tmp_path, capsys):
    preds = tmp_path / "partial"
    (preds / "clean").mkdir(parents=True)
    shutil.copy(exported / "clean" / "dataset" / "poses" / "00.txt", preds / "clean" / "00.txt")
    out = tmp_path / "bench"
    code = main(["benchmark", "robustness", "--store", str(store), "-o", str(out), "--methods", "zero-motion",
                 "--conditions", "lidar-dropout", "--predictions", f"gt:lidar={preds}"])
    err = capsys.readouterr().err
    assert code != 0
    assert "lidar-dropout/moderate/cs0/00.txt" in err and "sequence 00 under lidar-dropout moderate" in err
    assert not list((out / "cells").rglob("*.json")) if (out / "cells").exists() else True
    for bad in ("gt=preds", f"gt:sonar={preds}", f"g/t:lidar={preds}"):
        assert main(["benchmark", "robustness", "--store", str(store), "-o", str(tmp_path / "b2"), "--methods",
                     "zero-motion", "--predictions", bad]) != 0


def test_an_export_is_refused_into_its_own_input_and_replaced_only_with_overwrite(store, exported, tmp_path, capsys):
    assert main(["benchmark", "export", "--store", str(store), "-o", str(exported), "--conditions",
                 "lidar-dropout", "-q"]) != 0
    assert "--overwrite" in capsys.readouterr().err
    assert main(["benchmark", "export", "--store", str(store), "-o", str(store / "x"), "-q"]) != 0
    other = tmp_path / "someone"
    other.mkdir()
    (other / "keep.txt").write_text("mine")
    assert main(["benchmark", "export", "--store", str(store), "-o", str(other), "-q"]) != 0
    assert (other / "keep.txt").read_text() == "mine"
