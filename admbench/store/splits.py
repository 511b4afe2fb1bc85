"""Which of a store's sequences belong to a split (`train` / `test`): the `split` attribute the readers write."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path


def split_sequences(paths: Sequence[str | Path], split: str) -> list[str] | None:
    """The sequences of the stores at ``paths`` whose `split` attribute is ``split``, in store and sequence order;
    None (meaning: every sequence) when no sequence of them has a split at all."""
    from admbench.store.reader import open_store

    names, any_split = [], False
    for path in paths:
        store = open_store(path)
        for name in store.sequences():
            value = store[name].attrs.get("split")
            any_split |= value is not None
            if value == split:
                names.append(name)
    return names if any_split else None
