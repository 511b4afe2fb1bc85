"""The admbench Zarr store: versioned layout, resumable writer, lazy reader, checker (DESIGN §4).

`open_store` is what the trainer uses; `StoreWriter` is used by the preprocessing pipeline;
`check_store` backs `admbench inspect --check`.
"""

from admbench.store.format import FORMAT_KEY, FORMAT_VERSION, ArraySpec, StoreError
from admbench.store.reader import SequenceView, Store, open_store
from admbench.store.writer import StoreWriter

__all__ = ["FORMAT_KEY", "FORMAT_VERSION", "ArraySpec", "StoreError", "Store", "SequenceView", "open_store",
           "StoreWriter", "check_store"]


def check_store(path, **kwargs):
    """Verify a store; returns the list of problems found (empty when it is sound)."""
    from admbench.store.check import check_store as _check

    return _check(path, **kwargs)
