"""Lazy read access to a store: the API the trainer uses.

Nothing is loaded on open; `read(seq, name, start, stop)` decompresses only the chunks of that
frame range.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterator

import numpy as np
import zarr

from admbench.store.format import FORMAT_KEY, FORMAT_VERSION, StoreError


class SequenceView:
    """One sequence group: its arrays (lazy zarr arrays), attributes and frame count."""

    def __init__(self, name: str, group: zarr.Group):
        self.name = name
        self.group = group
        self.attrs: dict[str, Any] = dict(group.attrs)
        self.arrays: dict[str, zarr.Array] = dict(group.arrays())

    def __len__(self) -> int:
        return int(self.attrs["frames"])

    def __contains__(self, name: str) -> bool:
        return name in self.arrays

    def read(self, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Frames [start, stop) of array `name`."""
        if name not in self.arrays:
            raise StoreError(f"sequence {self.name!r} has no array {name!r}; it has {', '.join(sorted(self.arrays))}")
        stop = len(self) if stop is None else stop
        if not 0 <= start <= stop <= len(self):
            raise StoreError(f"sequence {self.name!r}: frame range [{start}, {stop}) outside [0, {len(self)})")
        return self.arrays[name][start:stop]


class Store:
    """An opened store; index it with a sequence name."""

    def __init__(self, path: Path, root: zarr.Group):
        self.path = path
        self.root = root
        self.attrs: dict[str, Any] = dict(root.attrs)

    @property
    def complete(self) -> bool:
        return bool(self.attrs.get("complete"))

    @property
    def statistics(self) -> dict[str, Any]:
        """Per-stream, per-channel normalisation statistics {stream: {mean, std, count}}."""
        return self.attrs.get("statistics", {})

    def sequences(self) -> list[str]:
        """Sequence names in the order they were written."""
        return [name for name in self.attrs.get("sequences", []) if name in self.root]

    def __iter__(self) -> Iterator[str]:
        return iter(self.sequences())

    def __getitem__(self, name: str) -> SequenceView:
        if name not in self.attrs.get("sequences", []):
            raise StoreError(f"{self.path}: no sequence {name!r}; it has {', '.join(self.sequences()) or 'none'}")
        return SequenceView(name, self.root[name])

    def read(self, seq: str, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Frames [start, stop) of array `name` of sequence `seq`."""
        return self[seq].read(name, start, stop)


def open_store(path: str | Path, allow_incomplete: bool = False) -> Store:
    """Open a store read-only; refuses other format versions and (unless allowed) incomplete stores."""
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
    store = Store(path, root)
    if not store.complete and not allow_incomplete:
        raise StoreError(f"{path}: incomplete store (preprocessing was interrupted or failed); re-run the same "
                         "`admbench preprocess` command to resume it, or open with allow_incomplete=True")
    return store
