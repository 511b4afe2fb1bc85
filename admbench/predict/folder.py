"""Prediction folders: what `admbench predict` writes, when it is complete, and what `eval` accepts.

A prediction folder ``OUT`` holds `trajectories/<seq>.txt`, `ground_truth/<seq>.txt`, `router_weights/`,
an ownership marker (`admbench_output.json`, kind ``predictions``) written before anything else, and its
completion record `predict_summary.json`, written atomically after everything else. The marker names
the *request* (checkpoint content hash, the sequences with their stores' content hashes, the test-time
degradation); a folder holding another request is not written into without ``--overwrite``. The record
names the checkpoint (path, epoch, step, content hash, config hash), the stores, the sequences,
their pose counts and the SHA-256 of each trajectory and ground-truth file (eval refuses a file changed
since). A folder with a marker but no record is an interrupted (or running) prediction.

A prediction seed set is ``OUT/seed-N/`` (each an ordinary prediction folder) beside `OUT/seeds.json`
and a marker of kind ``prediction-seed-set``.

`resolve_sources` turns what `eval` (or a results spec) is given into one `PredictionSource` per run:
a prediction folder or its `trajectories/`, a prediction seed set (one source per seed), or a plain
folder of KITTI / TUM files written by any other tool (checked for nothing but its files, as before).

This module imports only the ground floor: it is the one part of `admbench.predict` that `eval` (which reads
prediction folders) imports, and it sits in a lower layer than the rest of the package (tests/test_layers.py).
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from admbench import json_io
from admbench.atomic import write_text_atomic
from admbench.digests import file_sha256
from admbench.errors import AdmbenchError, InputError
from admbench.ownership import (
    MARKER,
    OwnershipError,
    check_replaceable,
    output_kind,
    overlapping_input,
    read_marker,
    remove_owned,
    write_marker,
)
from admbench.seed_sets import SEEDS_FILE, read_seed_set, seed_folders

#: Marker kind of one prediction folder, and of a folder of per-seed prediction folders.
KIND = "predictions"
SET_KIND = "prediction-seed-set"
#: The completion record of a prediction folder (written last).
RECORD = "predict_summary.json"
RECORD_FORMAT = 1
TRAJECTORIES = "trajectories"
#: Marker kinds of training outputs (a run folder, a folder of runs one per seed): not predictions.
TRAINING_KINDS = ("run", "seed-set")
GROUND_TRUTH = "ground_truth"


class PredictionFolderError(AdmbenchError):
    """A prediction folder that may not be written into, or that is not complete enough to score."""


# ---------------------------------------------------------------- writing (used by `admbench predict`)

def describe(request: dict[str, Any]) -> str:
    """A request in a few words: checkpoint (epoch) or seed set, sequences, degradation."""
    ck = request.get("checkpoint") or {}
    where = ck.get("path", "an unknown checkpoint")
    epoch = f" (epoch {ck['epoch']})" if ck.get("epoch") is not None else ""
    seeds = request.get("seeds")
    if seeds is not None:
        where = f"seed set {where} (seeds {', '.join(map(str, seeds))})"
    seqs = request.get("sequences")
    seqs = "every sequence" if seqs is None else (", ".join(seqs) or "no sequence")
    deg = request.get("degrade") or []
    return f"{where}{epoch} on {seqs}" + (f" with {', '.join(deg)}" if deg else "")


def identity(request: dict[str, Any]) -> Any:
    """What makes two predictions the same (the request's ``identity``: checkpoint content, sequences with
    their stores' content, degradation); None for a marker without one."""
    return request.get("identity")


def _refuse_inputs_inside(out: Path, inputs: Iterable[str | Path | None]) -> None:
    """An output folder inside an input (a store, a checkpoint file's folder is fine) is refused."""
    held = overlapping_input(out, inputs)
    if held is not None:
        same = Path(held).resolve() == out.resolve()
        raise OwnershipError(f"{out}: {'is' if same else 'contains'} the input {held}; choose another output folder")
    target = out.resolve()
    for item in (i for i in inputs if i is not None):
        path = Path(item).resolve()
        if path.is_dir() and path in target.parents and (path / "zarr.json").is_file():
            raise OwnershipError(f"{out}: lies inside the store {item}; choose an output folder outside it")


def prepare(out: str | Path, request: dict[str, Any], *, kind: str = KIND, overwrite: bool = False,
            inputs: Sequence[str | Path | None] = ()) -> Path:
    """Make ``out`` ready for a prediction of ``request``; returns it.

    An absent or empty folder, or one holding an earlier run of the same request (complete or interrupted),
    is used. ``overwrite`` deletes an admbench prediction folder (or prediction seed set) first and refuses
    anything else. Without it, a folder holding another prediction, or a folder admbench did not write, is
    refused in one line. The completion record of an earlier run is removed before anything is written, so
    a run killed now never leaves a folder that looks complete; then the marker is (re)written.
    """
    out = Path(out)
    _refuse_inputs_inside(out, inputs)
    if overwrite:
        remove_owned(out, (KIND, SET_KIND), inputs)   # refuses user folders, stores, runs, links, inputs
    elif out.exists() and not out.is_dir():
        raise PredictionFolderError(f"{out}: is a file, not a prediction folder; choose another output folder")
    elif out.is_dir() and any(out.iterdir()):
        found = output_kind(out)
        if found is None:
            raise PredictionFolderError(f"{out}: not empty and not an admbench prediction folder (no {MARKER}); "
                                        "choose a new or empty output folder")
        if found != kind:
            raise PredictionFolderError(f"{out}: is an admbench {found}, not a {kind} folder; choose another output "
                                        "folder" + (" or pass --overwrite" if found in (KIND, SET_KIND) else ""))
        held = (read_marker(out) or {}).get("request") or {}
        if identity(held) != identity(request):
            raise PredictionFolderError(f"{out}: holds the predictions of {describe(held)}; this prediction is "
                                        f"{describe(request)}; pass --overwrite to replace them or choose another "
                                        "output folder")
    out.mkdir(parents=True, exist_ok=True)
    (out / RECORD).unlink(missing_ok=True)
    write_marker(out, kind, request=request)
    return out


def content_digests(out: str | Path, sequences: Iterable[str]) -> dict[str, str]:
    """SHA-256 of each sequence's trajectory and ground-truth file, by path relative to ``out`` (the record's
    ``sha256``: eval refuses a file changed after prediction)."""
    out = Path(out)
    digests = {}
    for name in sequences:
        for sub in (TRAJECTORIES, GROUND_TRUTH):
            path = out / sub / f"{name}.txt"
            if path.is_file():
                digests[path.relative_to(out).as_posix()] = file_sha256(path)
    return digests


def write_record(out: str | Path, record: dict[str, Any]) -> Path:
    """Write the completion record of ``out`` (atomically; call it after every other file)."""
    path = Path(out) / RECORD
    body = {"admbench_predictions": RECORD_FORMAT, "complete": True, **record}
    write_text_atomic(path, json_io.dumps(body, indent=2, default=str) + "\n")
    return path


def read_record(folder: str | Path) -> dict[str, Any] | None:
    """The completion record of a prediction folder, None when there is none; an unreadable one is an error."""
    path = Path(folder) / RECORD
    if not path.is_file():
        return None
    try:
        record = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise PredictionFolderError(f"{path}: unreadable completion record ({exc})") from None
    if not isinstance(record, dict) or not isinstance(record.get("sequences"), list) or \
            not all(isinstance(s, str) for s in record["sequences"]):
        raise PredictionFolderError(f"{path}: not a completion record (no list of sequences)")
    poses = record.get("poses")
    if poses is not None and not (isinstance(poses, dict) and all(
            isinstance(k, str) and type(v) is int and v >= 0 for k, v in poses.items())):
        raise PredictionFolderError(f"{path}: damaged completion record (poses is not a count per sequence)")
    digests = record.get("sha256")
    if digests is not None and not (isinstance(digests, dict) and all(
            isinstance(k, str) and isinstance(v, str) and _inside(k) for k, v in digests.items())):
        raise PredictionFolderError(f"{path}: damaged completion record (sha256 is not a hash per file of the "
                                    "folder)")
    return record


def _inside(relative: str) -> bool:
    """A path relative to a prediction folder that stays inside it."""
    parts = Path(relative).parts
    return bool(parts) and not Path(relative).is_absolute() and ".." not in parts


# ---------------------------------------------------------------- reading (used by `admbench eval`, tables)

@dataclass(frozen=True)
class PredictionSource:
    """One run to score: the folder of trajectory files, and what admbench recorded about it."""

    label: str                          #: name in reports: `seed-N`, or the folder's name
    trajectories: Path                  #: folder with `<seq>.txt`
    given: Path                         #: the path as given
    record: dict[str, Any] | None       #: completion record (admbench prediction folders only)
    ground_truth: Path | None = None    #: the prediction folder's ground_truth/ (admbench prediction folders only)
    seed: int | None = None             #: the seed, for a member of a prediction seed set

    @property
    def prediction_folder(self) -> Path | None:
        return self.trajectories.parent if self.record is not None else None


def trajectory_names(folder: str | Path) -> list[str]:
    """Sequence names of the trajectory files in ``folder`` (`a/b.txt` -> `a/b`; hidden files left out)."""
    folder = Path(folder)
    return sorted(p.relative_to(folder).with_suffix("").as_posix() for p in folder.rglob("*.txt")
                  if p.is_file() and not any(part.startswith(".") for part in p.relative_to(folder).parts))


def _checked_prediction_folder(folder: Path, given: Path, label: str, seed: int | None = None,
                               trust_unhashed: bool = False) -> PredictionSource:
    """A prediction folder's trajectories, refused unless its completion record is there and matches the files
    (a record without file hashes only with ``trust_unhashed``: its files cannot be verified)."""
    record = read_record(folder)
    if record is None:
        raise PredictionFolderError(f"{folder}: incomplete prediction folder (no completion record {RECORD}: "
                                    "`admbench predict` was interrupted or is still running); rerun the same "
                                    "predict command")
    if not record.get("sha256") and not trust_unhashed:
        raise PredictionFolderError(f"{folder / RECORD}: the completion record holds no file hashes (written by an "
                                    "older admbench, or edited), so its trajectories cannot be verified; rerun the "
                                    "predict command, or pass --trust-unhashed to score them as they are")
    traj = folder / TRAJECTORIES
    listed = [str(s) for s in record["sequences"]]
    present = trajectory_names(traj) if traj.is_dir() else []
    missing = [s for s in listed if s not in present]
    extra = [s for s in present if s not in listed]
    if missing or extra:
        parts = ([f"missing {', '.join(missing)}"] if missing else []) + (
            [f"not predicted by its run: {', '.join(extra)}"] if extra else [])
        raise PredictionFolderError(f"{traj}: does not match its completion record {folder / RECORD} (sequences "
                                    f"{', '.join(listed)}): {'; '.join(parts)}")
    for relative, digest in (record.get("sha256") or {}).items():
        path = folder / relative
        if not path.is_file() or file_sha256(path) != digest:
            raise PredictionFolderError(f"{path}: {'differs from' if path.is_file() else 'missing, unlike'} the "
                                        f"file its completion record {folder / RECORD} names (SHA-256); the folder "
                                        "was changed after prediction; rerun the same predict command")
    gt = folder / GROUND_TRUTH
    return PredictionSource(label, traj, given, record, gt if gt.is_dir() else None, seed)


def _is_seed_set(path: Path) -> bool:
    kind = output_kind(path)
    return kind == SET_KIND or (kind is None and (path / SEEDS_FILE).is_file())


def resolve_source(path: str | Path, label: str | None = None, trust_unhashed: bool = False) -> list[PredictionSource]:
    """The runs behind one path: one for a prediction folder / trajectory folder, one per seed for a seed set."""
    path = Path(path)
    if not path.is_dir():
        raise InputError("prediction folder not found", path=path)
    kind = output_kind(path)
    if kind in TRAINING_KINDS or (kind is None and (path / "checkpoints").is_dir()):
        raise PredictionFolderError(f"{path}: is a training {'seed set' if kind == 'seed-set' else 'run'}, not "
                                    f"predictions; predict it first: admbench predict {path} STORE OUT")
    if _is_seed_set(path):
        record = read_seed_set(path)
        if record is None:
            raise PredictionFolderError(f"{path}: prediction seed set without its index {SEEDS_FILE}; rerun the "
                                        "same predict command")
        out = []
        for seed, folder in seed_folders(path).items():
            name = f"seed-{seed}" if label is None else f"{label}/seed-{seed}"
            if output_kind(folder) != KIND:
                raise PredictionFolderError(f"{folder}: seed {seed} of {path} is not a prediction folder")
            out.append(_checked_prediction_folder(folder, path, name, seed, trust_unhashed))
        return out
    name = label if label is not None else (
        (path.parent.name if path.name == TRAJECTORIES else path.name) or "prediction")
    if output_kind(path) == KIND:
        return [_checked_prediction_folder(path, path, name, trust_unhashed=trust_unhashed)]
    if path.name == TRAJECTORIES and output_kind(path.parent) == KIND:
        return [_checked_prediction_folder(path.parent, path, name, trust_unhashed=trust_unhashed)]
    for folder in (path, path.parent) if path.name == TRAJECTORIES else (path,):
        if _holds_admbench_record(folder):
            raise PredictionFolderError(f"{folder / MARKER}: missing or damaged (or of another kind), though "
                                        f"{folder / RECORD} is the completion record of an admbench prediction; "
                                        "rerun the same predict command")
    return [PredictionSource(name, path, path, None)]


def _holds_admbench_record(folder: Path) -> bool:
    """Whether ``folder`` holds a completion record `write_record` wrote (a stray file of that name does not count)."""
    try:
        record = json.loads((folder / RECORD).read_text())
    except (OSError, ValueError):
        return False
    return isinstance(record, dict) and "admbench_predictions" in record


def resolve_sources(paths: Sequence[str | Path], trust_unhashed: bool = False) -> list[PredictionSource]:
    """Every run behind ``paths`` (labels made unique); one path that is a seed set gives `seed-N` labels."""
    paths = [Path(p) for p in paths]
    if not paths:
        raise AdmbenchError("no prediction folder given")
    sources: list[PredictionSource] = []
    for path in paths:
        sources += resolve_source(path, None if len(paths) == 1 or not _is_seed_set(path) else
                                  (path.name or str(path)), trust_unhashed=trust_unhashed)
    seen: dict[str, int] = {}
    unique = []
    for s in sources:
        n = seen.get(s.label, 0)
        seen[s.label] = n + 1
        unique.append(s if n == 0 else replace(s, label=f"{s.label}-{n + 1}"))
    traj = {}
    for s in unique:
        key = s.trajectories.resolve()
        if key in traj:
            raise AdmbenchError(f"{s.given}: the same predictions as {traj[key]} are given twice")
        traj[key] = s.given
    return unique


def sequence_names(source: PredictionSource) -> list[str]:
    """The sequences a source holds (its record's, for a prediction folder)."""
    if source.record is not None:
        return [str(s) for s in source.record["sequences"]]
    if not source.trajectories.is_dir():
        raise InputError("prediction folder not found", path=source.trajectories)
    return trajectory_names(source.trajectories)


def check_pose_counts(source: PredictionSource, loaded: dict) -> None:
    """A prediction folder's trajectories hold the pose counts its record names (a file changed afterwards is
    refused)."""
    poses = (source.record or {}).get("poses") or {}   # checked by `read_record`: a count per sequence
    for name, traj in loaded.items():
        want = poses.get(name)
        if want is not None and len(traj) != want:
            raise PredictionFolderError(f"{traj.path}: {len(traj)} poses, its completion record "
                                        f"{source.trajectories.parent / RECORD} says {want}; the file was changed "
                                        "after prediction")


def replace_folder(tmp: Path, final: Path, kind: str, inputs: Sequence[str | Path] = ()) -> None:
    """Move the finished folder ``tmp`` to ``final``, replacing an earlier admbench output of ``kind`` there."""
    if final.exists() or final.is_symlink():
        check_replaceable(final, kind, inputs)
        old = final.with_name(f".{final.name}.old-{os.getpid()}")
        os.replace(final, old)
        os.replace(tmp, final)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, final)
