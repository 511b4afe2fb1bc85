"""Resumable, crash-safe writing of a store, by one writer holding the store's lock.

Frames are written in blocks that coincide with shards, so each block write replaces whole
shard files (zarr writes them atomically), and blocks may be written by any process, in any
order: `write_block_arrays` writes the data of one block and touches no metadata. Only the
`StoreWriter` (the parent) creates arrays, journals blocks and writes attributes. After a block
is on disk its record (per-array content hashes, statistics sums, counters, invalid frames) is
journalled, replaced atomically. A run killed at any point therefore resumes by redoing the
unjournalled blocks, giving the same bytes as an uninterrupted run. The store is marked
``complete`` only by `finish`, which also writes every block's hashes for the readers' checks.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import zarr

from admbench import json_io
from admbench.atomic import write_atomic
from admbench.store.format import (
    DEFAULT_SHARD_FRAMES,
    FORMAT_KEY,
    FORMAT_VERSION,
    PROGRESS_FILE,
    ArraySpec,
    StoreError,
    compressor,
)
from admbench.store.hashing import array_hash, block_hash, metadata_hash, sequence_hash
from admbench.store.lock import LOCK_FILE, StoreLock


def write_block_arrays(store: str | Path, sequence: str, start: int, data: dict[str, np.ndarray]) -> dict[str, str]:
    """Write frames [start, start+n) of each array of `sequence`; return each array's block hash.

    Safe to run in many processes at once on different blocks (each block is its own shard or
    chunk files); it only opens existing arrays and never writes metadata.
    """
    hashes = {}
    n = None
    with zarr.config.set({"array.write_empty_chunks": True}):  # every block has its files: a missing one is damage
        for key, values in data.items():
            n = len(values) if n is None else n
            if len(values) != n:
                raise RuntimeError(f"block of {sequence}: {key} has {len(values)} frames, others {n}")
            arr = zarr.open_array(str(Path(store) / sequence / key), mode="r+", zarr_format=3)
            arr[start:start + n] = values
            hashes[key] = array_hash(values)
    return hashes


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


def _entries(path: Path) -> list[str]:
    """Names in the folder ``path`` but the write lock (a run killed right after taking it leaves only that)."""
    return [e.name for e in os.scandir(path) if e.name != LOCK_FILE]


def check_output(path: str | Path, *, overwrite: bool = False, inputs: Iterable[str | Path | None] = ()) -> None:
    """Refuse, before any input is read, an output folder a store may not be written to.

    A store is written into a new or empty folder, resumed in an interrupted admbench store, and with
    ``overwrite`` replaces only an admbench store (complete or interrupted) that holds none of ``inputs``
    and is not reached through a symbolic link (`admbench.ownership`). Anything else is one `StoreError`
    / `OwnershipError` line naming the folder; nothing is touched.
    """
    from admbench.ownership import STORE, check_replaceable, is_store

    path = Path(path)
    if path.is_symlink() and not path.exists():
        raise StoreError(f"{path}: is a symbolic link to {os.readlink(path)}, which does not exist; remove the link "
                         "or choose another output folder")
    for item in inputs:   # a store inside its own input (a dataset, a bag folder) would be read as data next time
        if item is not None and Path(item).resolve() in path.resolve().parents:
            raise StoreError(f"{path}: lies inside the input {item}; write the store outside the data it is made from")
    if overwrite:
        if path.is_dir() and not path.is_symlink() and not _entries(path):
            return  # an empty folder (or one holding only a dead run's lock): nothing to delete
        check_replaceable(path, STORE, [i for i in inputs if i is not None])
        return
    if not path.exists():
        return
    if not path.is_dir():
        raise StoreError(f"{path}: is a file, not a store folder; choose another output folder")
    if _entries(path) and not is_store(path):
        raise StoreError(f"{path}: exists and is not an admbench store (no zarr.json with {FORMAT_KEY}); a store is "
                         "written only into a new or empty folder, choose another output folder")


class CompleteStore(StoreError):
    """The store asked for is already complete, with the same dataset and parameters: a rerun has nothing to do."""


class StoreWriter:
    """Create a new store, or resume an interrupted one written with the same parameters.

    ``overwrite`` deletes an existing admbench store at ``path`` first, and nothing else: a folder
    that is not an admbench store, that equals or contains one of ``inputs`` (the raw paths read),
    or that is a symbolic link is refused (`check_output`).
    """

    def __init__(self, path: str | Path, *, dataset: str, params: dict[str, Any], resume: bool = True,
                 overwrite: bool = False, shard_frames: int = DEFAULT_SHARD_FRAMES,
                 inputs: Iterable[str | Path | None] = ()):
        from admbench.ownership import STORE, remove_owned

        self.path = Path(path)
        self.shard_frames = int(shard_frames)
        self.params = _jsonable(params)
        self.dataset = dataset
        self._progress_path = self.path / PROGRESS_FILE
        inputs = [i for i in inputs if i is not None]
        check_output(self.path, overwrite=overwrite, inputs=inputs)
        self.lock = StoreLock(self.path)
        self.lock.check_free()  # before anything is touched, --overwrite included
        if overwrite and self.path.is_dir() and _entries(self.path):
            remove_owned(self.path, STORE, inputs)
        existed = self.path.is_dir()
        fresh = not existed or not _entries(self.path)
        self.lock.acquire()
        try:
            self._open(fresh, resume)
        except BaseException:
            self.lock.release()
            if fresh:
                if existed:  # the folder was empty: remove only what this run put in it
                    for name in _entries(self.path):
                        child = self.path / name
                        if child.is_dir() and not child.is_symlink():
                            shutil.rmtree(child, ignore_errors=True)
                        else:
                            child.unlink(missing_ok=True)
                else:
                    shutil.rmtree(self.path, ignore_errors=True)
            raise
        self.resumed_frames = sum(s["frames_done"] for s in self.progress["sequences"].values())

    def _open(self, fresh: bool, resume: bool) -> None:
        if not fresh:
            self._open_existing(resume)
        else:
            # The root attributes go into the first zarr.json (one atomic write): there is never a zarr.json
            # here without `admbench_format`, so an interrupted creation is still recognised as a store.
            self.root = zarr.open_group(str(self.path), mode="a", zarr_format=3, attributes={
                FORMAT_KEY: FORMAT_VERSION, "dataset": self.dataset, "params": self.params,
                "shard_frames": self.shard_frames, "complete": False, "sequences": []})
            self.progress: dict[str, Any] = {"sequences": {}}
            self._save_progress()

    def _open_existing(self, resume: bool) -> None:
        where = str(self.path)
        try:
            self.root = zarr.open_group(where, mode="r+", zarr_format=3)
        except Exception as exc:  # noqa: BLE001 - any failure means: not a store we can resume
            raise StoreError(f"{where}: exists and is not a Zarr v3 store ({exc}); "
                             "choose another output folder") from None
        attrs = dict(self.root.attrs)
        if attrs.get(FORMAT_KEY) != FORMAT_VERSION:
            raise StoreError(f"{where}: exists with {FORMAT_KEY}={attrs.get(FORMAT_KEY)!r} (this admbench writes "
                             f"{FORMAT_VERSION}); pass --overwrite to rebuild it")
        if attrs.get("complete"):
            if attrs.get("dataset") != self.dataset or attrs.get("params") != self.params:
                diff = _param_diff(attrs.get("params") or {}, self.params)
                raise StoreError(f"{where}: is already a complete store, made with other parameters ({diff}); "
                                 "pass --overwrite to rebuild it, or choose another output folder")
            raise CompleteStore(f"{where}: already complete, made with the same data and parameters; nothing to do "
                                "(--overwrite rebuilds it)")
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
        try:
            self.progress = json.loads(self._progress_path.read_text())
        except ValueError:
            raise StoreError(f"{where}/{PROGRESS_FILE}: unreadable progress journal; pass --overwrite to rebuild "
                             "the store") from None

    def _save_progress(self) -> None:
        text = json_io.dumps(self.progress)

        def write(tmp: Path) -> None:
            with open(tmp, "w") as fh:
                fh.write(text)

        # on disk before it names blocks as done; a failure (a full disk) keeps the previous journal
        write_atomic(self._progress_path, write, fsync=True)

    def sequence(self, name: str, n_frames: int, arrays: list[ArraySpec], attrs: dict[str, Any]) -> None:
        """Create the group and arrays of a sequence (or check them against an interrupted run)."""
        attrs = _jsonable({**attrs, "frames": int(n_frames), "arrays": sorted(a.name for a in arrays)})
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
        self.progress["sequences"][name] = {"frames": int(n_frames), "frames_done": 0, "blocks": {}}
        self._save_progress()

    def frames_done(self, name: str) -> int:
        """Frames of `name` in blocks already journalled by this or an interrupted run."""
        entry = self.progress["sequences"].get(name)
        return 0 if entry is None else int(entry["frames_done"])

    def pending_blocks(self, name: str) -> list[tuple[int, int]]:
        """(start, stop) of every block of `name` not journalled yet, in frame order."""
        entry = self.progress["sequences"][name]
        n, step = entry["frames"], self.shard_frames
        return [(s, min(s + step, n)) for s in range(0, n, step) if str(s) not in entry["blocks"]]

    def blocks(self, name: str) -> list[dict[str, Any]]:
        """The per-block records journalled for `name`, in frame order."""
        journal = self.progress["sequences"][name]["blocks"]
        return [journal[k] for k in sorted(journal, key=int)]

    def journal(self, name: str, start: int, stop: int, record: dict[str, Any]) -> None:
        """Record that frames [start, stop) of every array are on disk; `record["hashes"]` per array."""
        entry = self.progress["sequences"][name]
        if start % self.shard_frames or (stop - start != self.shard_frames and stop != entry["frames"]):
            raise RuntimeError(f"block [{start}, {stop}) of {name} is not one shard of {self.shard_frames} frames")
        if str(start) in entry["blocks"]:
            raise RuntimeError(f"block of {name} at frame {start} written twice")
        if "hashes" not in record:
            raise RuntimeError(f"block record of {name} at frame {start} has no array hashes")
        entry["blocks"][str(start)] = _jsonable(record)
        entry["frames_done"] += stop - start
        self._save_progress()

    def write_block(self, name: str, start: int, data: dict[str, np.ndarray], record: dict[str, Any]) -> None:
        """Write frames [start, start+n) of every array here, then journal the block with `record`."""
        hashes = write_block_arrays(self.path, name, start, data)
        self.journal(name, start, start + len(next(iter(data.values()))), {**record, "hashes": hashes})

    def finish(self, root_attrs: dict[str, Any], sequence_attrs: dict[str, dict[str, Any]]) -> None:
        """Write the final attributes and block hashes, mark the store complete, drop journal and lock."""
        for name, entry in self.progress["sequences"].items():
            if entry["frames_done"] != entry["frames"]:
                raise RuntimeError(f"sequence {name}: {entry['frames_done']} of {entry['frames']} frames written")
        for name in self.progress["sequences"]:
            blocks = self.blocks(name)
            arrays = sorted(blocks[0]["hashes"]) if blocks else []
            per_array = {a: [b["hashes"][a] for b in blocks] for a in arrays}
            attrs = {"block_hashes": per_array, "content_hash": sequence_hash(block_hash(b["hashes"]) for b in blocks),
                     **sequence_attrs.get(name, {})}
            self.root[name].attrs.update(_jsonable(attrs))
        final = {**dict(self.root.attrs), **_jsonable(root_attrs), "complete": True}
        digest = metadata_hash(final, {name: dict(self.root[name].attrs) for name in final.get("sequences", [])})
        self.root.attrs.update({**_jsonable(root_attrs), "complete": True, "metadata_hash": digest})   # one write
        self._progress_path.unlink()
        self.lock.release()

    def close(self) -> None:
        """Give up the lock (the store stays resumable)."""
        self.lock.release()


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
