"""Names that become paths are checked where they enter; outputs never leave their folder or follow a link out."""

from __future__ import annotations

import os
import shutil

import pytest

from admbench.cli.main import main
from admbench.errors import InputError
from admbench.eval.trajectory_io import prediction_file
from admbench.output_paths import OutputPathError, check_name, name_problem, output_file, refuse_input

BAD = ["../x", "../../../outside/y", "/etc/passwd", "a/../b", "a//b", ".", "..", "", "a\\b", "-rf", "a b", "x\n"]


@pytest.mark.parametrize("bad", BAD)
def test_a_name_that_could_leave_its_folder_is_refused(bad):
    assert name_problem(bad) is not None
    with pytest.raises(InputError, match="sequence name"):
        check_name(bad)
    with pytest.raises(InputError):
        prediction_file("out/trajectories", bad)


@pytest.mark.parametrize("good", ["00", "10", "Town01/ClearNoon/static", "Town05", "drive_0027", "kitti-05.bag"])
def test_dataset_names_pass(good):
    assert check_name(good) == good


def test_one_part_names_refuse_a_separator():
    assert name_problem("a/b", parts=False) is not None and name_problem("run1", parts=False) is None


def test_output_file_refuses_links_and_escapes(tmp_path):
    out, elsewhere = tmp_path / "out", tmp_path / "dataset"
    out.mkdir()
    elsewhere.mkdir()
    assert output_file(out, "trajectories/05.txt") == out / "trajectories" / "05.txt"
    with pytest.raises(OutputPathError, match="outside"):
        output_file(out, "../x.txt")
    os.symlink(elsewhere, out / "ground_truth")
    with pytest.raises(OutputPathError, match="symbolic link inside the output"):
        output_file(out, "ground_truth/05.txt")
    link = tmp_path / "link"
    os.symlink(out, link)
    with pytest.raises(OutputPathError, match="symbolic link"):
        output_file(link, "trajectories/05.txt")


def test_refuse_input(tmp_path):
    (tmp_path / "pred").mkdir()
    f = tmp_path / "pred" / "05.txt"
    f.write_text("x")
    with pytest.raises(OutputPathError, match="is the input"):
        refuse_input(f, [f])
    with pytest.raises(OutputPathError, match="lies inside the input"):
        refuse_input(f, [tmp_path / "pred"])
    assert refuse_input(tmp_path / "report.json", [tmp_path / "pred"]) == tmp_path / "report.json"


@pytest.mark.parametrize("command", [["baseline", "kiss-icp", "kitti", "DATA", "-o", "OUT"],
                                     ["preprocess", "kitti", "DATA", "-o", "OUT"]])
def test_a_path_like_sequence_option_is_refused_before_any_work(tmp_path, capsys, command):
    data = tmp_path / "data"
    data.mkdir()
    args = [str(data) if a == "DATA" else str(tmp_path / "out") if a == "OUT" else a for a in command]
    code = main([*args, "-s", "../../../outside/y"])
    err = capsys.readouterr().err
    assert code == 2 and "sequence name '../../../outside/y' is not a valid name" in err and "Traceback" not in err, err
    assert not (tmp_path / "outside").exists() and not (tmp_path / "out").exists()


def test_eval_json_never_replaces_an_input(tmp_path, capsys):
    from admbench.eval import write_kitti
    from tests.curves import curve

    gt, pred = tmp_path / "poses", tmp_path / "pred"
    write_kitti(gt / "05.txt", curve(120))
    write_kitti(pred / "05.txt", curve(120, seed=1, noise=0.05))
    before = (pred / "05.txt").read_bytes(), (gt / "05.txt").read_bytes()
    for target in (pred / "05.txt", gt / "05.txt", pred):
        code = main(["eval", str(pred), "--gt", str(gt), "--json", str(target)])
        err = capsys.readouterr().err
        assert code == 2 and "Traceback" not in err and "--json" in err, err
    assert ((pred / "05.txt").read_bytes(), (gt / "05.txt").read_bytes()) == before
    assert main(["eval", str(pred), "--gt", str(gt), "--json", str(pred / "report.json")]) == 0   # a new file beside


@pytest.mark.parametrize("bad", ["../../../evilname", "/abs", "a/../b", "a\\b", "x\ny", "."])
def test_eval_name_that_would_slip_out_of_a_result_zip_is_refused(tmp_path, capsys, bad):
    from admbench.eval import write_kitti
    from tests.curves import curve

    gt, pred = tmp_path / "poses", tmp_path / "pred"
    write_kitti(gt / "05.txt", curve(120))
    write_kitti(pred / "05.txt", curve(120, seed=1, noise=0.05))
    code = main(["eval", str(pred), "--gt", str(gt), "--save-results", str(tmp_path / "res"), "--name", bad])
    err = capsys.readouterr().err
    assert code == 2 and "--name" in err and "not usable as a name" in err and "Traceback" not in err, err
    assert not (tmp_path / "res").exists()


def test_eval_names_with_spaces_and_seeds_are_fine():
    from admbench.output_paths import check_label

    assert check_label("ADM-Fusion (ours)", "--name") == "ADM-Fusion (ours)"
    assert check_label("lvio/seed-1", "--name") == "lvio/seed-1"


def test_experiment_routing_refuses_its_input_store_as_output_before_training(tmp_path, capsys):
    from tests.train.fake_store import make_fake_store

    store = make_fake_store(tmp_path / "s.zarr", frames=24)
    before = sorted(p.relative_to(store) for p in store.rglob("*"))
    for out in (store, store / "inside", tmp_path):
        code = main(["experiment", "routing", str(store), "-o", str(out), "--train-sequences", "a",
                     "--test-sequences", "b"])
        err = capsys.readouterr().err
        assert code == 2 and "the output would be, hold or lie inside the input" in err and "Traceback" not in err, err
    assert sorted(p.relative_to(store) for p in store.rglob("*")) == before


def test_preprocess_rosbag_refuses_a_path_like_sequence_name_before_writing(tmp_path, capsys):
    bag = tmp_path / "05.bag"
    bag.write_bytes(b"#ROSBAG V2.0\n")
    out = tmp_path / "s.zarr"
    code = main(["preprocess", "rosbag", str(bag), "-o", str(out), "--names", "../../evil", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "--names: sequence name '../../evil' is not a valid name" in err and "Traceback" not in err
    assert not out.exists() and not (tmp_path.parent / "evil").exists()


def test_rerunning_a_finished_preprocess_is_a_no_op(tmp_path, capsys):
    """As the demo reuses finished steps: the same command on a complete store exits 0 and says so."""
    raw = tmp_path / "raw"
    assert main(["synth", "kitti", "-o", str(raw), "-s", "00", "--frames", "12", "--image-size", "64x20",
                 "--lidar-beams", "8", "--lidar-columns", "128", "--workers", "1", "--no-progress"]) == 0
    args = ["preprocess", "kitti", str(raw / "odometry" / "dataset"), "--raw", str(raw / "raw"), "-o",
            str(tmp_path / "s.zarr"), "--no-progress", "--lidar-height", "16", "--lidar-width", "64"]
    assert main(args) == 0
    capsys.readouterr()
    assert main(args) == 0
    assert "already complete, made with the same data and parameters; nothing to do" in capsys.readouterr().out
    assert main([*args[:-1], "32"]) == 2
    assert "made with other parameters (lidar.width: 64 then, 32 now)" in capsys.readouterr().err


@pytest.mark.parametrize("link", ["ground_truth", "trajectories", "router_weights"])
def test_predict_never_writes_through_a_link_inside_its_folder(tmp_path, capsys, link):
    """A prediction folder whose subfolder is a link into a dataset: refused, the dataset untouched."""
    from admbench.cli.main import main as admbench
    from tests.train.fake_store import make_fake_store

    store = make_fake_store(tmp_path / "s.zarr", {"a": "train", "c": "test"}, frames=24)
    run = tmp_path / "run"
    tiny = ["model.d_model=16", "model.expert_hidden=16", "model.ffn_hidden=16", "model.head_hidden=16",
            "model.router_hidden=16", "model.imu_hidden=16", "model.lidar_channels=[4,8,8]",
            "model.lidar_motion_channels=[8,8]", "train.window=4", "train.stride=2", "model.sensors=LIO"]
    args = ["train", "tiny", "--store", str(store), "--out", str(run), "--epochs", "1", "--quiet"]
    for s in tiny:
        args += ["--set", s]
    assert admbench(args) == 0
    dataset = tmp_path / "dataset"
    dataset.mkdir()
    (dataset / "c.txt").write_text("the dataset's own poses\n")
    out = tmp_path / "pred"
    predict = ["predict", str(run), str(store), "-o", str(out), "-s", "c", "--checkpoint", "latest"]
    assert admbench(predict) == 0                      # a prediction folder of this very request ...
    shutil.rmtree(out / link)
    (out / "predict_summary.json").unlink()            # ... left incomplete, its subfolder now a link out
    os.symlink(dataset, out / link)
    capsys.readouterr()
    code = admbench(predict)
    err = capsys.readouterr().err
    assert code == 2 and "symbolic link" in err and "Traceback" not in err, err
    assert (dataset / "c.txt").read_text() == "the dataset's own poses\n" and sorted(dataset.iterdir()) == [
        dataset / "c.txt"]


def test_an_empty_sequence_option_is_refused_not_read_as_all(tmp_path, capsys):
    data = tmp_path / "data"
    data.mkdir()
    code = main(["preprocess", "kitti", str(data), "-o", str(tmp_path / "s.zarr"), "-s", ""])
    err = capsys.readouterr().err
    assert code == 2 and "give at least one sequence name" in err, err


def test_outputs_inside_their_inputs_are_refused(tmp_path, capsys):
    from tests.train.fake_store import make_fake_store

    store = make_fake_store(tmp_path / "s.zarr", frames=24)
    before = sorted(p.relative_to(store) for p in store.rglob("*"))
    assert main(["train", "tiny", "--store", str(store), "--out", str(store / "run"), "--epochs", "1", "-q"]) == 2
    assert "lies inside the store" in capsys.readouterr().err
    data = tmp_path / "dataset"
    (data / "sequences").mkdir(parents=True)
    assert main(["preprocess", "kitti", str(data), "-o", str(data / "s.zarr")]) == 2
    assert "lies inside the input" in capsys.readouterr().err
    assert sorted(p.relative_to(store) for p in store.rglob("*")) == before and not (data / "s.zarr").exists()


def test_a_store_whose_sequence_metadata_is_not_json_is_one_line(tmp_path, capsys):
    from tests.train.fake_store import make_fake_store

    store = make_fake_store(tmp_path / "s.zarr", frames=24)
    (store / "a" / "pose" / "zarr.json").write_bytes(b"\xff\xfe{not json")
    assert main(["inspect", str(store), "--check"]) != 0
    err = capsys.readouterr().err
    assert "sequence a: its metadata" in err and "Traceback" not in err, err


def test_an_empty_eval_name_is_refused(tmp_path, capsys):
    from admbench.eval import write_kitti
    from tests.curves import curve

    gt, pred = tmp_path / "poses", tmp_path / "pred"
    write_kitti(gt / "05.txt", curve(120))
    write_kitti(pred / "05.txt", curve(120, seed=1, noise=0.05))
    assert main(["eval", str(pred), "--gt", str(gt), "--name", ""]) == 2
    assert "--name: give one non-empty name per run" in capsys.readouterr().err
