"""Lazy read access to a store: the API the trainer, predict and `eval --gt STORE` use.

Opening a complete store checks that every array and every shard file is there; the first read
of a block of an array decodes the whole block and checks it against the hash journalled when it
was written, so damaged data stops the run with sequence, array and shard named instead of being
used (a missing shard would otherwise read as zeros). Otherwise nothing is loaded on open;
`read(seq, name, start, stop)` decompresses only the chunks of that frame range.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import zarr

from admbench.store import bounds, integrity
from admbench.store.format import DEFAULT_SHARD_FRAMES, FORMAT_KEY, FORMAT_VERSION, StoreError
from admbench.store.hashing import metadata_hash


class ReadCache:
    """A byte budget for whole arrays kept in memory after their first read, shared by a store's sequences.

    Training reads short windows at random places: from disk each read decodes its shard's chunks again
    (most of an epoch's time on small models); from memory it is a copy. The bytes are the same either way."""

    def __init__(self, budget_bytes: int):
        self.budget, self.used = int(budget_bytes), 0

    def take(self, nbytes: int) -> bool:
        """Reserve ``nbytes`` if they fit in what is left of the budget."""
        if self.used + nbytes > self.budget:
            return False
        self.used += nbytes
        return True


class SequenceView:
    """One sequence group: its arrays (lazy zarr arrays), attributes and frame count."""

    def __init__(self, name: str, group: zarr.Group, store_path: Path | None = None,
                 shard_frames: int = DEFAULT_SHARD_FRAMES, verify: bool = False, cache: ReadCache | None = None):
        self.cache = cache
        self._held: dict[str, np.ndarray] = {}
        self.name = name
        self.group = group
        self.attrs: dict[str, Any] = dict(group.attrs)
        with warnings.catch_warnings():  # a member without zarr.json is reported as a missing array instead
            warnings.simplefilter("ignore")
            self.arrays: dict[str, zarr.Array] = dict(group.arrays())
        self.store_path = store_path
        # sizes the metadata claims are bounded before anything is sized by them
        self._frames = bounds.check_frames(Path(store_path or "store"), name, self.attrs.get("frames"))
        for array_name, arr in self.arrays.items():
            bounds.check_frame_bytes(Path(store_path or "store"), name, array_name, tuple(arr.shape),
                                     arr.dtype.itemsize)
        self.shard_frames = int(shard_frames)
        self.verify = verify
        self._verified: set[tuple[str, int]] = set()

    def check_files(self) -> None:
        """Every listed array and every shard file present, else StoreError naming the first missing one."""
        for name in integrity.missing_arrays(self.attrs.get("arrays", []), self.arrays):
            raise StoreError(f"{self.store_path}: sequence {self.name}, array {name}: missing (no zarr.json); "
                             "the store is damaged, rebuild it with `admbench preprocess --overwrite`")
        for name, arr in sorted(self.arrays.items()):
            bounds.check_array_frames(self.store_path, self.name, name, tuple(arr.shape), len(self))
            gone = integrity.missing_shards(self.store_path, self.name, arr, len(self), self.shard_frames)
            if gone:
                raise StoreError(f"{self.store_path}: "
                                 f"{integrity.where(self.name, name, gone[0], self.shard_frames, len(self))}"
                                 f": shard file missing ({len(gone)} missing in this array); the store is damaged, "
                                 "rebuild it with `admbench preprocess --overwrite`")

    def _check_blocks(self, name: str, start: int, stop: int) -> None:
        hashes = self.attrs.get("block_hashes", {}).get(name)
        n, step = len(self), self.shard_frames
        for index in range(start // step, -(-stop // step) if stop > start else start // step):
            if (name, index) in self._verified:
                continue
            place = f"{self.store_path}: {integrity.where(self.name, name, index, step, n)}"
            try:
                values = integrity.read_block(self.arrays[name], index, step, n)
            except PermissionError as exc:
                raise StoreError(f"{place}: {exc}") from None
            except ValueError as exc:
                raise StoreError(f"{place}: {exc}; the store is damaged, rebuild it") from None
            problem = integrity.hash_problem(values, hashes[index] if hashes and index < len(hashes) else None)
            if problem:
                raise StoreError(f"{place}: {problem}; the store is damaged, rebuild it")
            self._verified.add((name, index))

    def __len__(self) -> int:
        return self._frames

    def __contains__(self, name: str) -> bool:
        return name in self.arrays

    def read(self, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Frames [start, stop) of array `name`."""
        if name not in self.arrays:
            raise StoreError(f"sequence {self.name!r} has no array {name!r}; it has {', '.join(sorted(self.arrays))}")
        stop = len(self) if stop is None else stop
        if not 0 <= start <= stop <= len(self):
            raise StoreError(f"sequence {self.name!r}: frame range [{start}, {stop}) outside [0, {len(self)})")
        held = self._held.get(name)
        if held is None and self.cache is not None and self.cache.take(int(self.arrays[name].nbytes)):
            held = self._held[name] = self._read(name, 0, len(self))
        if held is not None:
            return held[start:stop].copy()   # a fresh array, as a read from disk gives
        return self._read(name, start, stop)

    def _read(self, name: str, start: int, stop: int) -> np.ndarray:
        if self.verify:
            self._check_blocks(name, start, stop)
        try:
            return self.arrays[name][start:stop]
        except Exception as exc:  # noqa: BLE001 - decoding failures of unverified reads
            denied = integrity.permission_problem(exc)
            if denied:
                raise StoreError(f"{self.store_path}: sequence {self.name}, array {name}, frames {start}-{stop - 1}: "
                                 f"{denied}") from None
            raise StoreError(f"{self.store_path}: sequence {self.name}, array {name}, frames {start}-{stop - 1}: "
                             f"cannot be decoded ({type(exc).__name__}); the store is damaged") from None


class Store:
    """An opened store; index it with a sequence name."""

    def __init__(self, path: Path, root: zarr.Group, verify: bool = False, cache_bytes: int = 0):
        self.path = path
        self.root = root
        self.cache = ReadCache(cache_bytes) if cache_bytes > 0 else None
        self.attrs: dict[str, Any] = dict(root.attrs)
        bounds.check_sequence_list(path, self.attrs.get("sequences", []))
        self.shard_frames = bounds.check_shard_frames(path, self.attrs.get("shard_frames", DEFAULT_SHARD_FRAMES))
        self.verify = verify
        self._views: dict[str, SequenceView] = {}

    @property
    def complete(self) -> bool:
        return bool(self.attrs.get("complete"))

    @property
    def statistics(self) -> dict[str, Any]:
        """Per-stream, per-channel normalisation statistics {stream: {mean, std, count}}."""
        return self.attrs.get("statistics", {})

    def sequences(self) -> list[str]:
        """Sequence names in the order they were written."""
        return [name for name in self.attrs.get("sequences", []) if self._has_group(name)]

    def _has_group(self, name: str) -> bool:
        """Whether the root holds the group ``name``; a group whose zarr.json cannot be read is a StoreError."""
        try:
            return name in self.root
        except Exception as exc:  # noqa: BLE001 - zarr's JSON, Unicode, type and validation errors alike
            why = (str(exc).splitlines() or [""])[0][:120]
            raise StoreError(f"{self.path}: sequence {name}: its zarr.json cannot be read ({type(exc).__name__}: "
                             f"{why}); the store is damaged, rebuild it with `admbench preprocess "
                             "--overwrite`") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self.sequences())

    def __getitem__(self, name: str) -> SequenceView:
        if name not in self.attrs.get("sequences", []):
            raise StoreError(f"{self.path}: no sequence {name!r}; it has {', '.join(self.sequences()) or 'none'}")
        if name not in self._views:  # one view per sequence, so each block is verified once
            try:
                group = self.root[name]
                self._views[name] = SequenceView(name, group, self.path, self.shard_frames, self.verify, self.cache)
            except StoreError:
                raise
            except Exception as exc:  # noqa: BLE001 - zarr's JSON, Unicode, type and validation errors alike
                why = (str(exc).splitlines() or [""])[0][:120]
                raise StoreError(f"{self.path}: sequence {name}: its metadata (zarr.json of the group or an array) "
                                 f"cannot be read ({type(exc).__name__}: {why}); the store is damaged, rebuild it "
                                 "with `admbench preprocess --overwrite`") from None
        return self._views[name]

    def read(self, seq: str, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Frames [start, stop) of array `name` of sequence `seq`."""
        return self[seq].read(name, start, stop)


def metadata_problem(store: Store) -> str | None:
    """Why a complete store's attributes are not the ones it was written with (an edited `zarr.json`: statistics,
    a split, a calibration, a parameter), or None when its metadata hash matches."""
    recorded = store.attrs.get("metadata_hash")
    if recorded is None:
        return "complete store without its metadata hash; rebuild it with `admbench preprocess --overwrite`"
    names = store.attrs.get("sequences", [])
    got = metadata_hash(store.attrs, {name: dict(store.root[name].attrs) for name in names if name in store.root})
    if got != recorded:
        return ("its metadata (statistics, splits, calibration or parameters in a zarr.json) differs from what was "
                f"written (hash {got[:12]}…, recorded {str(recorded)[:12]}…): edited after preprocessing; rebuild it "
                "with `admbench preprocess --overwrite`")
    return None


def open_store(path: str | Path, allow_incomplete: bool = False, verify: bool = True,
               cache_bytes: int = 0) -> Store:
    """Open a store read-only; refuses other format versions and (unless allowed) incomplete stores.

    ``verify`` (complete stores): check every array and shard file now, and each block's content
    hash on its first read. ``cache_bytes``: keep whole arrays in memory after their first read, up to
    this many bytes (`ReadCache`).
    """
    path = Path(path)
    if not path.exists():
        raise StoreError(f"{path}: no such store")
    try:
        root = zarr.open_group(str(path), mode="r", zarr_format=3)
    except Exception as exc:  # noqa: BLE001 - any failure to open means the same to the user
        raise StoreError(f"{path}: not a Zarr v3 store ({exc})") from None
    version = root.attrs.get(FORMAT_KEY)
    if version is None:
        raise StoreError(f"{path}: not an admbench store (no {FORMAT_KEY} attribute)")
    if version != FORMAT_VERSION:
        raise StoreError(f"{path}: store format {version}, this admbench reads format {FORMAT_VERSION}; "
                         "re-create it with this version's `admbench preprocess`")
    store = Store(path, root, verify=False, cache_bytes=cache_bytes)
    if not store.complete and not allow_incomplete:
        raise StoreError(f"{path}: incomplete store (preprocessing was interrupted or failed); re-run the same "
                         "`admbench preprocess` command to resume it, or open with allow_incomplete=True")
    if verify and store.complete:
        store.verify = True
        for name in store.sequences():   # sizes bounded, files present
            store[name].check_files()
        problem = metadata_problem(store)
        if problem:
            raise StoreError(f"{path}: {problem}")
    return store
