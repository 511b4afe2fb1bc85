"""`admbench.atomic`: a failed write leaves the old file and no temporary; the mode is the umask's."""

from __future__ import annotations

import os
import stat

import pytest

from admbench import atomic
from admbench.atomic import write_atomic, write_text_atomic


def test_text_replaces_the_file_with_the_umask_mode(tmp_path):
    path = tmp_path / "sub" / "a.txt"
    write_text_atomic(path, "old")
    write_text_atomic(path, "néw\n")
    assert path.read_text(encoding="utf-8") == "néw\n"
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask
    assert [p.name for p in path.parent.iterdir()] == ["a.txt"]


@pytest.mark.parametrize("temp", [None, "a.bin.tmp"])
def test_a_failing_writer_keeps_the_old_file_and_no_temporary(tmp_path, temp):
    path = tmp_path / "a.bin"
    path.write_bytes(b"old")

    def half(tmp):
        tmp.write_bytes(b"ha")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        write_atomic(path, half, temp=None if temp is None else tmp_path / temp)
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.bin"]


def test_the_callback_writes_a_path_of_its_own_and_fsync_is_asked(tmp_path, monkeypatch):
    synced = []
    monkeypatch.setattr(atomic.os, "fsync", lambda fd: synced.append(fd))
    path = tmp_path / "b.zip"
    write_atomic(path, lambda tmp: tmp.write_bytes(b"zip"), fsync=True, temp=tmp_path / "b.zip.tmp")
    assert path.read_bytes() == b"zip" and len(synced) == 1
    write_text_atomic(path, "plain")
    assert len(synced) == 1
