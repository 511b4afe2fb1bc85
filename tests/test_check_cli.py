"""`admbench check kitti|carla-loc DIR`: what a dataset folder holds and lacks, before a long preprocess.

On the project's own synthetic trees (complete: exit 0, and the command it calls ready does run), on copies
with a file or folder taken away (exit 1, naming the file and the archive to fetch, and a preprocess that still
runs, which does), on the real KITTI samples of tests/data, and on bad usage (exit 2, one line)."""

from __future__ import annotations

import json
import shlex
import shutil
from pathlib import Path

import pytest

from admbench.cli.main import main
from tests.cli_output import one_error_line

ODO = Path("odometry") / "dataset"
RAW = Path("raw") / "2011_10_03"


@pytest.fixture(scope="module")
def synth_kitti(tmp_path_factory) -> Path:
    from admbench.synth import generate_kitti

    root = tmp_path_factory.mktemp("check_kitti") / "kitti"
    generate_kitti(root, sequences=("00", "05"), frames=6, seed=1, image_size=(64, 20), lidar_beams=8,
                   lidar_columns=128, workers=1)
    return root


@pytest.fixture(scope="module")
def synth_carla(tmp_path_factory) -> Path:
    from admbench.synth import generate_carla_loc
    from admbench.synth.carla_loc import CarlaSensors

    root = tmp_path_factory.mktemp("check_carla") / "carla"
    sensors = CarlaSensors(lidar_channels=16, lidar_points_per_second=16 * 360 * 10, camera_width=32,
                           camera_height=24)
    generate_carla_loc(root, towns=("Town02",), frames=12, weathers=("ClearNoon",), dynamics=("static",),
                       sensors=sensors, shadows=False, workers=1)
    return root


def _copy(src: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(src, tmp_path / src.name))


def _check(capsys, *args: str) -> tuple[int, str]:
    code = main(["check", *args])
    return code, capsys.readouterr().out


def _report(capsys, *args: str) -> tuple[int, dict]:
    code, out = _check(capsys, *args, "--json")
    return code, json.loads(out)


def _runs(command: str, out: Path) -> int:
    """Run a preprocess command the report printed, into ``out`` (no progress, one worker)."""
    argv = shlex.split(command)
    assert argv[:2] == ["admbench", "preprocess"], command
    argv[argv.index("-o") + 1] = str(out)
    return main([*argv[1:], "-q", "-j", "1"])


def test_a_complete_synthetic_kitti_tree_is_ready_and_the_ready_command_runs(synth_kitti, capsys, tmp_path):
    code, out = _check(capsys, "kitti", str(synth_kitti))
    assert code == 0, out
    assert f"KITTI raw: {synth_kitti / 'raw'} (found beside the tree" in out
    assert out.count("odometry: velodyne 6, image_2 6, times 6, poses 6; calib.txt P0-P3, Tr") == 2
    assert "raw 2011_10_03_drive_0001 (frames 0-5): _sync velodyne timestamps 6, _extract OXTS" in out
    assert "to fetch" not in out and "still works" not in out
    code, report = _report(capsys, "kitti", str(synth_kitti / ODO))
    assert code == 0 and report["ready"] and report["exit_code"] == 0 and report["to_fetch"] == []
    assert list(report["units"]) == ["00", "05"]
    seq = report["units"]["00"]
    assert seq["frames"] == {"velodyne": 6, "image_2": 6, "times": 6, "poses": 6} and seq["problems"] == []
    assert seq["raw"]["sync_frames"] == 6 and seq["raw"]["sync_oxts"] == 6
    assert seq["raw"]["extract_oxts"] > 50          # 100 Hz over six 10 Hz frames
    assert report["command"] == (f"admbench preprocess kitti {synth_kitti / ODO} --raw {synth_kitti / 'raw'} "
                                 "-o kitti.zarr")
    assert _runs(report["command"], tmp_path / "kitti.zarr") == 0


def test_a_missing_folder_is_named_with_its_archive_and_what_still_runs_does(synth_kitti, capsys, tmp_path):
    root = _copy(synth_kitti, tmp_path)
    shutil.rmtree(root / ODO / "sequences/05/image_2")
    shutil.rmtree(root / RAW / "2011_10_03_drive_0002_extract")
    code, out = _check(capsys, "kitti", str(root))
    assert code == 1, out
    assert f"missing: {root / ODO / 'sequences/05/image_2'}: folder not found [fetch data_odometry_color.zip]" in out
    assert f"missing: {root / RAW / '2011_10_03_drive_0002_extract'}: folder not found" in out
    assert "to fetch:\n  data_odometry_color.zip\n  2011_10_03_drive_0002_extract.zip\n" in out
    assert "not ready: admbench preprocess kitti" in out and "would stop (2 problem(s) above)" in out
    code, report = _report(capsys, "kitti", str(root))
    assert code == 1 and not report["ready"]
    assert report["to_fetch"] == ["data_odometry_color.zip", "2011_10_03_drive_0002_extract.zip"]
    assert report["units"]["05"]["frames"]["image_2"] is None
    works = {w["command"].split(" -o kitti.zarr")[1]: w["gives_up"] for w in report["still_works"]}
    assert works == {" --sensors lidar,imu --imu-source sync": "no camera, 10 Hz IMU from the _sync drives",
                     " --sensors lidar": "no camera, no IMU", " -s 00": "leaves out 05"}
    best = report["still_works"][0]["command"]
    assert _runs(best, tmp_path / "k.zarr") == 0
    assert main(["preprocess", "kitti", str(root / ODO), "--raw", str(root / "raw"), "-o", str(tmp_path / "x.zarr"),
                 "-q"]) == 2   # the default command does stop, as the report said
    capsys.readouterr()


def test_mismatched_counts_and_a_damaged_scan_are_named(synth_kitti, capsys, tmp_path):
    root = _copy(synth_kitti, tmp_path)
    seq = root / ODO / "sequences/00"
    (seq / "velodyne/000003.bin").unlink()
    (seq / "velodyne/000000.bin").write_bytes(b"\0" * 17)
    (seq / "image_2/000006.png").write_bytes((seq / "image_2/000000.png").read_bytes())
    times = root / ODO / "sequences/05/times.txt"
    times.write_text("".join(times.read_text().splitlines(keepends=True)[:5]))
    code, out = _check(capsys, "kitti", str(root))
    assert code == 1, out
    assert (f"mismatch: {seq / 'velodyne'}: 5 files for 6 frames: 1 frame(s) without a file (first 000003.bin) "
            "[fetch data_odometry_velodyne.zip]") in out
    assert f"damaged: {seq / 'velodyne/000000.bin'}: size 17 bytes is not a positive multiple of 16" in out
    assert f"note: {seq / 'image_2'}: 1 file(s) beyond the 6 frames of poses/times (not read)" in out
    assert f"mismatch: {root / ODO / 'poses/05.txt'}: 6 poses but times.txt has 5 lines" in out
    assert "odometry: velodyne 5, image_2 7, times 6, poses 6" in out


def test_a_damaged_mapping_beside_the_tree_is_named(synth_kitti, capsys, tmp_path):
    root = _copy(synth_kitti, tmp_path)
    (root / "odometry/mapping.txt").write_text("Nr. Sequence name Start End\n00: drive_1 0 5\n")
    code, out = _check(capsys, "kitti", str(root))
    assert code == 1
    assert f"damaged: {root / 'odometry/mapping.txt'}: bad mapping entry '00: drive_1 0 5' (line 2)" in out


def test_only_sync_drives_work_with_imu_source_sync(synth_kitti, capsys, tmp_path):
    root = _copy(synth_kitti, tmp_path)
    for drive in ("0001", "0002"):
        shutil.rmtree(root / RAW / f"2011_10_03_drive_{drive}_extract")
    code, report = _report(capsys, "kitti", str(root))
    assert code == 1
    assert report["to_fetch"] == ["2011_10_03_drive_0001_extract.zip", "2011_10_03_drive_0002_extract.zip"]
    assert report["still_works"][0]["command"].endswith("-o kitti.zarr --imu-source sync")
    code, out = _check(capsys, "kitti", str(root), "--imu-source", "sync")
    assert code == 0, out
    assert "IMU source: sync (10 Hz _sync OXTS)" in out
    assert f"(only for --imu-source extract) missing: {root / RAW / '2011_10_03_drive_0001_extract'}" in out
    assert out.rstrip().endswith("-o kitti.zarr --imu-source sync")


def test_without_raw_drives_the_drive_archives_are_listed_and_no_imu_runs(synth_kitti, capsys, tmp_path):
    root = _copy(synth_kitti, tmp_path)
    shutil.rmtree(root / "raw")
    code, out = _check(capsys, "kitti", str(root))
    assert code == 1
    assert "KITTI raw: none (no --raw given, no raw/ beside the tree)" in out
    assert ("to fetch:\n  2011_10_03_drive_0001_extract.zip\n  2011_10_03_drive_0001_sync.zip\n  2011_10_03_calib.zip\n"
            "  2011_10_03_drive_0002_extract.zip\n  2011_10_03_drive_0002_sync.zip\n") in out
    assert f"  admbench preprocess kitti {root / ODO} -o kitti.zarr --sensors lidar,rgb   # no IMU" in out


def test_sequence_03_has_no_raw_drive_to_fetch(synth_kitti, capsys, tmp_path):
    root = _copy(synth_kitti, tmp_path)
    (root / ODO / "sequences/05").rename(root / ODO / "sequences/03")
    (root / ODO / "poses/05.txt").rename(root / ODO / "poses/03.txt")
    code, report = _report(capsys, "kitti", str(root))
    assert code == 1 and report["to_fetch"] == []
    assert "removed from KITTI raw" in report["units"]["03"]["problems"][0]["message"]
    gives_up = [w["gives_up"] for w in report["still_works"]]
    assert gives_up == ["no IMU where a sequence has no raw drive", "no IMU", "leaves out 03"]
    assert report["still_works"][0]["command"].endswith("--allow-missing-imu")


def test_an_empty_folder_lists_the_odometry_archives(capsys, tmp_path):
    code, report = _report(capsys, "kitti", str(tmp_path))
    assert code == 1 and report["units"] == {}
    assert report["to_fetch"] == ["data_odometry_velodyne.zip", "data_odometry_color.zip", "data_odometry_calib.zip",
                                  "data_odometry_poses.zip"]


def test_the_real_kitti_samples_lack_images_and_raw_drives(real_fixtures, capsys, tmp_path):
    odo = real_fixtures / "kitti_odom_seq00_velodyne"
    code, report = _report(capsys, "kitti", str(odo))
    assert code == 1
    assert report["units"]["00"]["frames"] == {"velodyne": 6, "image_2": None, "times": 6, "poses": 6}
    assert report["units"]["00"]["calib"] is True
    assert report["to_fetch"] == ["data_odometry_color.zip", "2011_10_03_drive_0027_extract.zip",
                                  "2011_10_03_drive_0027_sync.zip", "2011_10_03_calib.zip"]
    assert [w["command"] for w in report["still_works"]] == [f"admbench preprocess kitti {odo} -o kitti.zarr "
                                                             "--sensors lidar"]
    assert _runs(report["still_works"][0]["command"], tmp_path / "real.zarr") == 0
    raw = real_fixtures / "kitti_raw_2011_09_26_drive_0001"
    code, out = _check(capsys, "kitti", str(odo), "--raw", str(raw))
    assert code == 1
    assert ("the mapping (the devkit table) gives raw frames 0-4540 (4541) but the sequence has 6 frames; give "
            "--mapping with its frames") in out   # a trimmed sequence: preprocess --raw would stop there
    copy = _copy(odo, tmp_path)
    (copy / "mapping.txt").write_text("Nr.  Sequence name  Start  End\n00: 2011_09_26_drive_0001 000000 000005\n")
    code, report = _report(capsys, "kitti", str(copy), "--raw", str(raw))
    assert code == 1
    assert report["units"]["00"]["raw"]["calib_missing"] == []     # the three real calib files are there
    assert report["to_fetch"] == ["data_odometry_color.zip", "2011_09_26_drive_0001_sync.zip",
                                  "2011_09_26_drive_0001_extract.zip"]


def test_nothing_is_decoded(synth_kitti, capsys, monkeypatch):
    import cv2
    import pykitti.utils

    def refuse(*_args, **_kwargs):
        raise AssertionError("a scan or an image was decoded")

    monkeypatch.setattr(pykitti.utils, "load_velo_scan", refuse)
    monkeypatch.setattr(cv2, "imread", refuse)
    monkeypatch.setattr("numpy.fromfile", refuse)
    assert _check(capsys, "kitti", str(synth_kitti))[0] == 0


def test_a_complete_synthetic_carla_loc_root_is_ready(synth_carla, capsys, tmp_path):
    code, out = _check(capsys, "carla-loc", str(synth_carla))
    assert code == 0, out
    assert "common_data.pkl: IMU" in out and "lidar stamps 12, rgb stamps 12, radar stamps 12" in out
    assert "  sequence Town02/ClearNoon/static: lidar 12 (shared by the town's weathers), rgb 12, radar 12" in out
    assert out.rstrip().endswith(f"ready: admbench preprocess carla-loc {synth_carla} -o carla.zarr")
    code, report = _report(capsys, "carla-loc", str(synth_carla))
    assert code == 0 and report["ready"]
    assert report["units"]["Town02/ClearNoon/static"]["frames"] == {"lidar": 12, "rgb": 12, "radar": 12}
    assert report["units"]["Town02"]["stamps"] == {"lidar": 12, "rgb": 12, "radar": 12}


def test_carla_loc_missing_radar_and_a_short_lidar_folder_are_named(synth_carla, capsys, tmp_path):
    root = _copy(synth_carla, tmp_path)
    shutil.rmtree(root / "Town02/radar")
    (root / "Town02/lidar/static/11.pkl").unlink()
    code, out = _check(capsys, "carla-loc", str(root))
    assert code == 1
    assert f"mismatch: {root / 'Town02/lidar/static'}: 11 lidar files but 12 timestamps in common_data.pkl" in out
    assert f"missing: {root / 'Town02/radar/static'}: no radar folder (map another name with --radar-dir" in out
    code, report = _report(capsys, "carla-loc", str(root))
    assert [w["command"] for w in report["still_works"]] == [
        f"admbench preprocess carla-loc {root} -o carla.zarr --sensors lidar,rgb,imu --count-mismatch trim"]
    (root / "Town02/common_data.pkl").unlink()
    code, out = _check(capsys, "carla-loc", str(root))
    assert code == 1 and f"missing: {root / 'Town02/common_data.pkl'}: not found" in out
    code, out = _check(capsys, "carla-loc", str(tmp_path))
    assert code == 1 and f"{tmp_path}: no <Town>/common_data.pkl here" in out


@pytest.mark.parametrize("args", [["kitti", "{nope}"], ["carla-loc", "{nope}"], ["kitti", "{tmp}", "--raw", "{nope}"],
                                  ["kitti", "{tmp}", "--mapping", "{nope}"]])
def test_no_such_folder_is_one_error_line_and_exit_2(args, capsys, tmp_path):
    nope = tmp_path / "nope"
    argv = [a.format(nope=nope, tmp=tmp_path) for a in args]
    assert main(["check", *argv]) == 2
    one_error_line(capsys, nope)
