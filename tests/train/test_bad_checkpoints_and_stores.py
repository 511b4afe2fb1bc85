"""Zero-byte and refused checkpoints, a full disk while saving one, and a NaN LiDAR frame in a store:
one line naming the file (and sequence, frame, array), exit 2, nothing half-written left behind."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest
import torch

from admbench.checkpoints import files as ckpt_module
from admbench.checkpoints.files import LATEST, load_checkpoint, save_checkpoint
from admbench.cli.main import main
from admbench.disk_full import DiskFullError
from tests.train.fake_store import make_fake_store
from tests.train.test_trainer import SMALL

NAN_FRAME = 9


def _train_args(store: Path, out: Path) -> list[str]:
    args = ["train", "tiny", "--store", str(store), "--out", str(out), "--epochs", "1", "--quiet"]
    for s in SMALL:
        args += ["--set", s]
    return args


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A clean store, a run trained on it, and a copy of the store with one NaN LiDAR frame."""
    base = tmp_path_factory.mktemp("runs")
    store = make_fake_store(base / "clean.zarr", frames=24)
    assert main(_train_args(store, base / "run")) == 0
    bad = make_fake_store(base / "nan.zarr", frames=24, nan_lidar=("a", NAN_FRAME))
    return store, base / "run", bad


def test_zero_byte_checkpoint(tmp_path, capsys, trained):
    store, _, _ = trained
    empty = tmp_path / "epoch_001.pt"
    empty.write_bytes(b"")
    assert main(["predict", str(empty), str(store), "-o", str(tmp_path / "pred")]) == 2
    err = _one_error_line(capsys)
    assert f"{empty}: empty checkpoint file (0 bytes" in err
    assert not (tmp_path / "pred").exists()


class _Payload:
    def __reduce__(self):
        return (os.system, ("touch /tmp/admbench_checkpoint_pwned",))


@pytest.mark.filterwarnings("ignore:Detected pickle protocol")
def test_refused_checkpoint_does_not_advise_unsafe_loading(tmp_path, capsys, trained):
    store, _, _ = trained
    evil = tmp_path / "evil.pt"
    torch.save({"format": 1, "model": _Payload()}, evil)
    assert main(["predict", str(evil), str(store), "-o", str(tmp_path / "pred")]) == 2
    err = _one_error_line(capsys)
    assert f"{evil}: refused" in err and "posix.system" in err
    assert "weights_only" not in err and "False" not in err
    assert not Path("/tmp/admbench_checkpoint_pwned").exists()


def _full_disk_save(obj, path, *args, **kwargs):
    """torch.save that writes part of the file, then fails as a full disk makes it fail."""
    Path(path).write_bytes(b"PK\x03\x04 partial")
    raise RuntimeError("[enforce fail at inline_container.cc:672] . PytorchStreamWriter failed writing file "
                       "data/3: file write failed")


@pytest.mark.parametrize("failure", ["torch", "oserror"])
def test_full_disk_during_checkpoint_save_keeps_previous(tmp_path, monkeypatch, failure):
    model = torch.nn.Linear(3, 2)
    folder = tmp_path / "checkpoints"
    first = save_checkpoint(folder / "epoch_001.pt", model=model, optimizer=None, epoch=1, step=5, config={"a": 1})
    before = first.read_bytes()

    def oserror_save(obj, path, *args, **kwargs):
        Path(path).write_bytes(b"partial")
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(ckpt_module.torch, "save", _full_disk_save if failure == "torch" else oserror_save)
    with pytest.raises(DiskFullError, match=r"epoch_002\.pt\.tmp: no space left on the device while writing a "
                                            r"checkpoint; the previous checkpoints .* are intact"):
        save_checkpoint(folder / "epoch_002.pt", model=model, optimizer=None, epoch=2, step=10, config={"a": 1})
    assert sorted(p.name for p in folder.iterdir()) == ["epoch_001.pt", LATEST]
    assert first.read_bytes() == before
    assert load_checkpoint(folder)["epoch"] == 1


def test_full_disk_during_training_is_one_line(tmp_path, monkeypatch, capsys, trained):
    store, _, _ = trained
    monkeypatch.setattr(ckpt_module.torch, "save", _full_disk_save)
    assert main(_train_args(store, tmp_path / "run")) == 2
    err = _one_error_line(capsys)
    assert "no space left on the device while writing a checkpoint" in err
    assert not list((tmp_path / "run").rglob("*.tmp"))


def test_nan_lidar_frame_found_when_training(tmp_path, capsys, trained):
    _, _, bad = trained
    assert main(_train_args(bad, tmp_path / "run")) == 2
    err = _one_error_line(capsys)
    assert f"{bad}, frame {NAN_FRAME}: sequence 'a', array 'lidar': 1 NaN or infinite value(s)" in err
    assert "loss is nan" not in err


def test_nan_lidar_frame_found_when_predicting(tmp_path, capsys, trained):
    _, run, bad = trained
    out = tmp_path / "pred"
    assert main(["predict", str(run), str(bad), "-o", str(out), "--sequences", "a", "--no-plots"]) == 2
    err = _one_error_line(capsys)
    assert f"{bad}, frame {NAN_FRAME}: sequence 'a', array 'lidar'" in err
    assert not (out / "trajectories").exists()


@pytest.mark.parametrize("pointer", [b"\xb0poch_0001.pt", b"", b" \n", b"epoch_0009.pt", b"../epoch_0001.pt",
                                     b"epoch_0001.pt\nepoch_0001.pt", b"epoch\x00.pt", b".", b"epoch_" + b"9" * 400])
def test_a_damaged_latest_pointer_is_one_error_naming_it(tmp_path, pointer):
    from admbench.checkpoints.files import resolve_checkpoint
    from admbench.errors import AdmbenchError

    ckpts = tmp_path / "run" / "checkpoints"
    ckpts.mkdir(parents=True)
    (ckpts / "epoch_0001.pt").write_bytes(b"weights")
    (tmp_path / "run" / "epoch_0001.pt").write_bytes(b"outside")
    (ckpts / LATEST).write_bytes(pointer)
    with pytest.raises(AdmbenchError, match=f"^{ckpts / LATEST}: ") as err:
        resolve_checkpoint(tmp_path / "run")
    assert "\n" not in str(err.value)
    (ckpts / LATEST).write_bytes(b"epoch_0001.pt\n")
    assert resolve_checkpoint(tmp_path / "run") == ckpts / "epoch_0001.pt"
