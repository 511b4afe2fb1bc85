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


def test_the_raw_side_is_read_back_by_pykitti_and_by_admbench_into_the_windows_a_method_sees(store, tmp_path):
    """`preprocess kitti EXPORT/F/dataset --raw EXPORT/F/raw` (the mapping.txt, the sync frame stamps, the extract
    OXTS, the raw calib) gives back the store's times, poses and extrinsics exactly, and the degraded IMU windows
    the built-in methods read: all 16 samples on clean data, the first 15 under imu-noise (the 16th of an interval
    is the next one's first in a stream; there the noise drew two values). pykitti.raw reads the same packets and
    finds no navigation solution in them."""
    import pykitti

    from admbench.benchmark.method_base import Job, degraded_stream
    from admbench.degrade.context import context_of
    from admbench.store import open_store

    out = tmp_path / "export"
    assert main(["benchmark", "export", "--store", str(store), "-o", str(out), "--conditions", "imu-noise",
                 "-q"]) == 0
    source = open_store(store)
    view = source["00"]
    raw = json.loads((out / "export.json").read_text())["folders"]["clean"]["sequences"]["00"]["raw"]
    assert raw == {"drive": view.attrs["raw"]["drive"], "date": view.attrs["raw"]["date"], "start": 0,
                   "end": FRAMES - 1, "oxts_packets": 15 * (FRAMES - 2) + 16}   # frame 0 has no interval
    ctx = context_of(view, 0, (dict(source.attrs).get("params") or {}).get("lidar") or {})
    for folder, condition, exact in (("clean", "clean", 16), ("imu-noise/moderate/cs0", "imu-noise", 15)):
        back = tmp_path / f"{condition}.zarr"
        assert main(["preprocess", "kitti", str(out / folder / "dataset"), "--raw", str(out / folder / "raw"),
                     "-o", str(back), "--no-progress", "-j", "1", "--lidar-height", "16", "--lidar-width", "128",
                     "--rgb-height", "24", "--rgb-width", "80"]) == 0
        again = open_store(back)["00"]
        np.testing.assert_array_equal(again.read("time"), view.read("time"))
        np.testing.assert_array_equal(again.read("pose"), view.read("pose"))
        for key in ("T_velo_imu", "T_cam0_velo", "time_origin"):
            np.testing.assert_array_equal(np.asarray(again.attrs[key]), np.asarray(view.attrs[key]))
        imu, ok = degraded_stream(view, Job(store, ["00"], condition, "moderate", 0), ctx, "imu", "imu",
                                  "imu_valid")
        np.testing.assert_array_equal(again.read("imu_valid").astype(bool), ok)
        np.testing.assert_allclose(again.read("imu")[ok][:, :exact], imu[ok][:, :exact], rtol=0, atol=1e-6)
        if exact == 15:
            assert np.abs(again.read("imu")[ok][:, 15] - imu[ok][:, 15]).max() > 1e-3   # the noise really differs
        drive = raw["drive"].split("_drive_")[1]
        pk = pykitti.raw(str(out / folder / "raw"), raw["date"], drive, dataset="extract")
        assert len(pk.oxts) == raw["oxts_packets"]
        np.testing.assert_allclose(pk.calib.T_velo_imu, view.attrs["T_velo_imu"], atol=1e-12)
        np.testing.assert_allclose(pk.calib.T_cam0_velo, view.attrs["T_cam0_velo"], atol=1e-12)
        assert all(o.packet.navstat == 0 and o.packet.numsats == 0 for o in pk.oxts)
        np.testing.assert_allclose([o.T_w_imu for o in pk.oxts], np.tile(np.eye(4), (len(pk.oxts), 1, 1)),
                                   atol=1e-9)   # no pose is handed over


def test_a_missing_imu_interval_is_a_gap_the_reader_marks_invalid():
    from admbench.benchmark.export_raw import imu_stream
    from admbench.preprocess.transforms.imu import imu_windows

    rng = np.random.default_rng(0)
    times = np.arange(6) * 0.1
    imu = rng.normal(size=(6, 16, 6))
    ok = np.array([False, True, True, False, True, True])
    t, x = imu_stream(times, imu, ok)
    assert len(t) == len(np.unique(t)) == 15 + 16 + 15 + 16
    windows, valid, reasons = imu_windows(t, x, times)
    np.testing.assert_array_equal(valid, ok)
    assert "gap" in reasons[3]
    np.testing.assert_allclose(windows[[2, 5]], imu[[2, 5]], atol=1e-12)   # an interval before a gap keeps its 16th
    np.testing.assert_allclose(windows[[1, 4]][:, :15], imu[[1, 4]][:, :15], atol=1e-12)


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


def test_a_drive_name_from_the_store_becomes_a_path_part_only_as_kitti_names_it():
    """The raw drive and date are read from the store's attributes and become folder names under the export:
    anything but ``DATE_drive_NNNN`` (a path out of the folder, say) is replaced by the time origin's own."""
    from admbench.benchmark.export_raw import drive_of

    assert drive_of({"raw": {"drive": "2011_09_30_drive_0018", "date": "2011_09_30"}}, 0) == \
        ("2011_09_30", "2011_09_30_drive_0018")
    for raw in ({"drive": "../../outside", "date": ".."}, {"drive": "2011_09_30_drive_0018", "date": "../x"},
                {"drive": "2011_09_30_drive_0018/..", "date": "2011_09_30"}, "not a dict"):
        found = drive_of({"raw": raw, "time_origin": "2011-10-03T12:00:00"}, 1)
        assert found == ("2011_10_03", "2011_10_03_drive_0002"), raw
    assert drive_of({"time_origin": "not a time"}, 0) == ("1970_01_01", "1970_01_01_drive_0001")
