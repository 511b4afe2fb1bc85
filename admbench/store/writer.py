"""Resumable, crash-safe writing of a store.

Frames are written in blocks that coincide with shards, so each block write replaces whole
shard files (zarr writes them atomically). After a block is on disk its index and the caller's
per-block record (statistics sums, counters, content hash) are appended to a progress journal,
replaced atomically. A run killed at any point therefore resumes at the first unjournalled block
and rewrites it from scratch, giving the same arrays as an uninterrupted run. The store is
marked ``complete`` only by `finish`.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import zarr

from admbench.store.format import (DEFAULT_SHARD_FRAMES, FORMAT_KEY, FORMAT_VERSION, PROGRESS_FILE, ArraySpec,
                                   StoreError, compressor)


def _jsonable(obj: Any) -> Any:
    """Normalise attrs to plain JSON types so that a stored copy compares equal to a fresh one."""
    return json.loads(json.dumps(obj, default=_json_default))


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, (Path, os.PathLike)):
        return str(obj)
    if isinstance(obj, (set, frozenset, tuple)):
        return list(obj)
    raise TypeError(f"cannot store {type(obj).__name__} in store attributes")


class StoreWriter:
    """Create a new store, or resume an interrupted one written with the same parameters."""

    def __init__(self, path: str | Path, *, dataset: str, params: dict[str, Any], resume: bool = True,
                 overwrite: bool = False, shard_frames: int = DEFAULT_SHARD_FRAMES):
        self.path = Path(path)
        self.shard_frames = int(shard_frames)
        self.params = _jsonable(params)
        self.dataset = dataset
        self._progress_path = self.path / PROGRESS_FILE
        if self.path.exists() and overwrite:
            shutil.rmtree(self.path)
        if self.path.exists():
            self._open_existing(resume)
        else:
            self.root = zarr.open_group(str(self.path), mode="w-", zarr_format=3)
            self.root.attrs.update({FORMAT_KEY: FORMAT_VERSION, "dataset": dataset, "params": self.params,
                                    "shard_frames": self.shard_frames, "complete": False, "sequences": []})
            self.progress: dict[str, Any] = {"sequences": {}}
            self._save_progress()
        self.resumed_frames = sum(s["frames_done"] for s in self.progress["sequences"].values())

    def _open_existing(self, resume: bool) -> None:
        where = str(self.path)
        try:
            self.root = zarr.open_group(where, mode="r+", zarr_format=3)
        except Exception as exc:  # noqa: BLE001 - any failure means: not a store we can resume
            raise StoreError(f"{where}: exists and is not a Zarr v3 store ({exc}); choose a new output or pass --overwrite")
        attrs = dict(self.root.attrs)
        if attrs.get(FORMAT_KEY) != FORMAT_VERSION:
            raise StoreError(f"{where}: exists with {FORMAT_KEY}={attrs.get(FORMAT_KEY)!r} (this admbench writes "
                             f"{FORMAT_VERSION}); pass --overwrite to rebuild it")
        if attrs.get("complete"):
            raise StoreError(f"{where}: is already a complete store; pass --overwrite to rebuild it")
        if not resume:
            raise StoreError(f"{where}: an interrupted store exists; resume it or pass --overwrite")
        if attrs.get("dataset") != self.dataset or attrs.get("params") != self.params:
            diff = _param_diff(attrs.get("params") or {}, self.params)
            raise StoreError(f"{where}: the interrupted store was started with other parameters ({diff}); "
                             "re-run with the same parameters to resume, or pass --overwrite")
        if attrs.get("shard_frames") != self.shard_frames:
            raise StoreError(f"{where}: the interrupted store uses shards of {attrs.get('shard_frames')} frames")
        if not self._progress_path.exists():
            raise StoreError(f"{where}: incomplete store without its progress journal {PROGRESS_FILE}; "
                             "pass --overwrite to rebuild it")
        self.progress = json.loads(self._progress_path.read_text())

    def _save_progress(self) -> None:
        tmp = self._progress_path.with_suffix(".tmp")
        try:
            with open(tmp, "w") as fh:
                json.dump(self.progress, fh)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, self._progress_path)
        except BaseException:  # e.g. a full disk: keep the previous journal, leave no partial one
            tmp.unlink(missing_ok=True)
            raise

    def sequence(self, name: str, n_frames: int, arrays: list[ArraySpec], attrs: dict[str, Any]) -> None:
        """Create the group and arrays of a sequence (or check them against an interrupted run)."""
        attrs = _jsonable({**attrs, "frames": int(n_frames)})
        if name in self.progress["sequences"]:
            group = self.root[name]
            for spec in arrays:
                have = group[spec.name]
                if tuple(have.shape) != (n_frames, *spec.frame_shape) or str(have.dtype) != spec.dtype:
                    raise StoreError(f"{self.path}/{name}/{spec.name}: interrupted store holds shape {have.shape} "
                                     f"{have.dtype}, this run needs {(n_frames, *spec.frame_shape)} {spec.dtype}")
            return
        group = self.root.require_group(name)
        for spec in arrays:
            chunks, shards = spec.chunking(self.shard_frames)
            group.create_array(spec.name, shape=(n_frames, *spec.frame_shape), dtype=spec.dtype, chunks=chunks,
                               shards=shards, compressors=compressor(), fill_value=0, overwrite=True)
        group.attrs.update(attrs)
        self.root.attrs["sequences"] = [*self.root.attrs["sequences"], name]
        self.progress["sequences"][name] = {"frames": int(n_frames), "frames_done": 0, "blocks": []}
        self._save_progress()

    def frames_done(self, name: str) -> int:
        """Frames of `name` already written by this or an interrupted run."""
        entry = self.progress["sequences"].get(name)
        return 0 if entry is None else int(entry["frames_done"])

    def blocks(self, name: str) -> list[dict[str, Any]]:
        """The per-block records journalled for `name`, in frame order."""
        return list(self.progress["sequences"][name]["blocks"])

    def write_block(self, name: str, start: int, data: dict[str, np.ndarray], record: dict[str, Any]) -> None:
        """Write frames [start, start+n) of every array, then journal the block with `record`."""
        entry = self.progress["sequences"][name]
        if start != entry["frames_done"]:
            raise RuntimeError(f"block of {name} starts at {start}, expected {entry['frames_done']}")
        if start % self.shard_frames:
            raise RuntimeError(f"block start {start} is not aligned to shards of {self.shard_frames} frames")
        group = self.root[name]
        n = None
        for key, values in data.items():
            n = len(values) if n is None else n
            if len(values) != n:
                raise RuntimeError(f"block of {name}: {key} has {len(values)} frames, others {n}")
            group[key][start:start + n] = values
        entry["frames_done"] = start + n
        entry["blocks"].append(_jsonable(record))
        self._save_progress()

    def finish(self, root_attrs: dict[str, Any], sequence_attrs: dict[str, dict[str, Any]]) -> None:
        """Write the final attributes, mark the store complete and drop the journal."""
        for name, entry in self.progress["sequences"].items():
            if entry["frames_done"] != entry["frames"]:
                raise RuntimeError(f"sequence {name}: {entry['frames_done']} of {entry['frames']} frames written")
        for name, attrs in sequence_attrs.items():
            self.root[name].attrs.update(_jsonable(attrs))
        self.root.attrs.update(_jsonable(root_attrs))
        self.root.attrs["complete"] = True
        self._progress_path.unlink()


def _param_diff(old: dict[str, Any], new: dict[str, Any], prefix: str = "") -> str:
    """A short description of the first differing parameter."""
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            sub = _param_diff(a, b, f"{prefix}{key}.")
            if sub:
                return sub
        elif a != b:
            return f"{prefix}{key}: {a!r} then, {b!r} now"
    return ""
