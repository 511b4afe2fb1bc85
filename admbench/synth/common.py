"""Helpers shared by the dataset writers: named seeded streams, all-or-nothing resumable output folders."""

from __future__ import annotations

import json
import shutil
import zlib
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from admbench.atomic import write_text_atomic
from admbench.errors import InputError


def stream(seed: int, *names) -> np.random.Generator:
    """An independent generator per (seed, purpose, ...), stable across runs and Python versions."""
    keys = [int(seed) & 0xFFFFFFFF] + [zlib.crc32(str(n).encode()) for n in names]
    return np.random.default_rng(np.random.SeedSequence(keys))


RESUME_DIR = ".resume"
"""Inside OUT.partial: the request being generated and one marker per finished frame."""


def _own_stage(stage: Path, kind: str) -> bool:
    """True when ``stage`` (OUT.partial) was left by an earlier run of this generator."""
    from admbench.ownership import output_kind

    return output_kind(stage) == kind or (stage / RESUME_DIR / "request.json").is_file()


def _check_out(out_dir: Path, overwrite: bool, kind: str, inputs: list[Path]) -> None:
    from admbench.ownership import check_replaceable, output_kind

    if out_dir.is_symlink():
        raise InputError("is a symbolic link; admbench writes (and replaces) only a real folder, pass the folder "
                         "it points to or a new one", path=out_dir)
    if overwrite:
        check_replaceable(out_dir, kind, inputs)  # refuses anything but an earlier output of this generator
        return
    if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        if output_kind(out_dir) == kind:
            raise InputError("output folder exists and is not empty (use --overwrite, or overwrite=True, to "
                             "replace it)", path=out_dir)
        raise InputError("output folder exists and is not empty, and admbench did not write it; choose a new or "
                         "empty folder", path=out_dir)


@contextmanager
def staged_output(out_dir: Path, overwrite: bool = False, request: dict | None = None, *, kind: str = "synth",
                  inputs=()):
    """Write into OUT.partial and move it to OUT only when everything succeeded.

    An interrupted or failed run leaves no OUT that looks complete. With a ``request`` (every option
    that changes the bytes written), a run cut short by Ctrl-C or a kill leaves OUT.partial behind and
    the same request resumes it: frames with a marker in ``frame_markers`` are not rendered again. A
    different request, or a run that failed with an error, starts from nothing.

    The output carries the ownership marker of ``kind`` (`admbench.ownership`), written into the stage
    before it is renamed to OUT. ``overwrite`` replaces only a folder with that marker that holds none of
    ``inputs`` (files the generator reads, e.g. a trajectory); anything else is refused before any work,
    as is an OUT.partial that this generator did not leave.
    """
    from admbench.ownership import remove_owned, write_marker

    out_dir = Path(out_dir)
    inputs = [Path(i) for i in inputs if i is not None]
    _check_out(out_dir, overwrite, kind, inputs)
    stage = out_dir.with_name(out_dir.name + ".partial")
    record = stage / RESUME_DIR / "request.json"
    wanted = json.dumps(request, sort_keys=True, default=str) if request is not None else None
    if stage.is_symlink() or (stage.exists() and not (stage.is_dir() and (not any(stage.iterdir())
                                                                           or _own_stage(stage, kind)))):
        raise InputError(f"the staging folder {stage.name} beside it exists and is not an unfinished output of "
                         "this generator; move it away", path=out_dir)
    resumable = wanted is not None and record.is_file() and record.read_text() == wanted
    if stage.exists() and not resumable:
        shutil.rmtree(stage)
    stage.mkdir(parents=True, exist_ok=True)
    write_marker(stage, kind, created=None)  # no time in it: the same request gives byte-identical output
    if wanted is not None:
        write_text_atomic(record, wanted)
    try:
        yield stage
    except BaseException as exc:
        if not (isinstance(exc, KeyboardInterrupt) and wanted is not None):   # keep a resumable stage
            shutil.rmtree(stage, ignore_errors=True)
        raise
    shutil.rmtree(stage / RESUME_DIR, ignore_errors=True)
    write_marker(stage, kind, created=None)
    if out_dir.is_dir() and not out_dir.is_symlink() and not any(out_dir.iterdir()):
        out_dir.rmdir()
    elif out_dir.exists() or out_dir.is_symlink():
        remove_owned(out_dir, kind, inputs)  # checked again: it may have changed while generating
    stage.rename(out_dir)


def frame_markers(stage: Path, name: str) -> Path:
    """The folder of finished-frame markers of sequence / town ``name`` inside a stage."""
    return stage / RESUME_DIR / "frames" / name


def file_crc32(path) -> str:
    """CRC32 of a file's bytes: part of a resume request when the output follows an input file."""
    return f"{zlib.crc32(Path(path).read_bytes()):08x}"


def rotate(points: np.ndarray, R: np.ndarray) -> np.ndarray:
    """points (N, 3) @ R.T as an einsum: numpy's BLAS path for this shape is 10-100x slower when its
    threads compete for the cores, and its last bits depend on the machine's BLAS kernel."""
    return np.einsum("ij,kj->ik", points, R)


def write_text(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
