"""`predict --checkpoint` takes latest, best, an epoch number or a file; the pointer files work as paths too."""

from __future__ import annotations

import json

import pytest

from admbench.checkpoints.files import load_checkpoint, resolve_checkpoint
from admbench.cli.main import main
from admbench.config import load_sections
from admbench.errors import AdmbenchError
from admbench.seed_sets import write_seed_set
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A 2-epoch IMU-only run on a 24-frame store (checkpoints epoch_0001.pt and epoch_0002.pt), seed 0 of a set."""
    base = tmp_path_factory.mktemp("choice")
    store = make_fake_store(base / "fake.zarr", frames=24)
    cfg = load_sections("tiny", SMALL + ["train.epochs=2", "train.logger=none", "model.sensors=[imu]"])
    run_training(cfg, TrainingRequest(base / "set" / "seed-0", stores=[store], progress=False))
    write_seed_set(base / "set", [0], complete=[0])
    return base / "set" / "seed-0", store


def _used(run_or_file, store, out, *extra) -> str:
    assert main(["predict", str(run_or_file), str(store), "-o", str(out), "--no-plots", "--device", "cpu", *extra]) == 0
    return json.loads((out / "predict_summary.json").read_text())["checkpoint"].rsplit("/", 1)[-1]


def test_latest_best_and_epoch_numbers(run, tmp_path):
    folder, store = run
    best = json.loads((folder / "checkpoints" / "best.json").read_text())["checkpoint"]
    assert _used(folder, store, tmp_path / "latest") == "epoch_0002.pt"
    assert _used(folder, store, tmp_path / "best", "--checkpoint", "best", "-s", "c") == best   # c: not validated on
    assert _used(folder, store, tmp_path / "e1", "--checkpoint", "1") == "epoch_0001.pt"
    assert _used(folder, store, tmp_path / "e2", "--checkpoint", "0002") == "epoch_0002.pt"


def test_best_is_refused_on_the_frames_it_was_chosen_on(run, tmp_path, capsys):
    """Validation is held in (the tails of a and b): `best` on a or b would be scored on its own selection data."""
    folder, store = run
    record = json.loads((folder / "validation.json").read_text())
    assert record["rule"].startswith("held-in") and [v["sequence"] for v in record["sequences"]] == ["a", "b"]
    # 24 frames: at least T+1 (T = 4), 10 %: 3
    assert [v["frames"] for v in record["sequences"]] == [[19, 24], [19, 24]]
    assert main(["predict", str(folder), str(store), "-o", str(tmp_path / "x"), "--no-plots", "--checkpoint", "best",
                 "-s", "a"]) == 2
    assert "chosen on validation frames of a" in capsys.readouterr().err and not (tmp_path / "x").exists()
    named = folder / "checkpoints" / "best"   # named as a file: the user asks for it
    assert _used(named, store, tmp_path / "y", "-s", "a") == json.loads((folder / "checkpoints" / "best.json")
                                                                        .read_text())["checkpoint"]
    selection = json.loads((tmp_path / "y" / "predict_summary.json").read_text())["checkpoint_selection"]
    assert selection["which"] == "named file" and selection["validation"].startswith("held-in")


def test_files_and_pointer_files_as_paths(run, tmp_path):
    folder, store = run
    ckpts = folder / "checkpoints"
    best = json.loads((ckpts / "best.json").read_text())["checkpoint"]
    assert _used(ckpts / "best.json", store, tmp_path / "a") == best
    assert _used(ckpts / "best", store, tmp_path / "b") == best
    assert _used(ckpts / "latest", store, tmp_path / "c") == "epoch_0002.pt"
    assert _used(folder, store, tmp_path / "d", "--checkpoint", str(ckpts / "epoch_0001.pt")) == "epoch_0001.pt"
    assert _used(folder, store, tmp_path / "e", "--checkpoint", "epoch_0001.pt") == "epoch_0001.pt"  # the run's
    assert _used(folder, store, tmp_path / "f", "--checkpoint", "checkpoints/best.json") == best
    assert load_checkpoint(ckpts / "best.json")["epoch"] == int(best[6:10])   # every loader takes the pointers


def test_a_seed_set_takes_an_epoch_number_but_not_a_file(run, tmp_path, capsys):
    folder, store = run
    out = tmp_path / "set"
    args = ["predict", str(folder.parent), str(store), "-o", str(out), "--no-plots", "--device", "cpu"]
    assert main(args + ["--checkpoint", "1"]) == 0
    assert json.loads((out / "seed-0" / "predict_summary.json").read_text())["checkpoint"].endswith("epoch_0001.pt")
    capsys.readouterr()
    assert main(args + ["--checkpoint", str(folder / "checkpoints" / "epoch_0001.pt"), "--overwrite"]) == 2
    assert "a file is one checkpoint; for the seed set" in _one_line(capsys)


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


def test_a_bad_choice_is_one_line_naming_it_and_what_is_accepted(run, tmp_path, capsys):
    folder, store = run
    args = ["predict", str(folder), str(store), "-o", str(tmp_path / "out"), "--no-plots", "--device", "cpu"]
    assert main(args + ["--checkpoint", "newest"]) == 2
    err = _one_line(capsys)
    assert "--checkpoint 'newest'" in err and "latest, best, an epoch number" in err and "checkpoint file" in err
    assert main(args + ["--checkpoint", "7"]) == 2
    assert _one_line(capsys) == f"error: {folder}: no checkpoint of epoch 7 (epochs kept: 1, 2)"
    assert main(args + ["--checkpoint", "0"]) == 2
    assert "epochs are counted from 1" in _one_line(capsys)
    assert not (tmp_path / "out").exists()
    with pytest.raises(AdmbenchError, match="epoch 2 is chosen from a run folder"):
        resolve_checkpoint(folder / "checkpoints" / "epoch_0001.pt", "2")
    (tmp_path / "best.json").write_text('{"metric": "x"}')
    with pytest.raises(AdmbenchError, match="damaged best-checkpoint record"):
        resolve_checkpoint(tmp_path / "best.json")
