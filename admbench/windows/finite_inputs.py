"""Non-finite model inputs are found where they are read, naming store, sequence, frame and array.

A NaN that reaches the model only shows up later as "loss is nan" (training) or as a NaN
trajectory written with exit 0 (prediction); checking each window as it is read costs one
`isfinite` pass over arrays that are about to be copied anyway.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from admbench.errors import InputError


def require_finite(values: np.ndarray, store: str | Path, sequence: str, first_frame: int, array: str) -> None:
    """Raise `InputError` at the first frame of ``values`` (frame axis first) holding NaN or infinity."""
    finite = np.isfinite(values)
    if finite.all():
        return
    per_frame = finite.reshape(len(values), -1).all(axis=1)
    k = int(np.flatnonzero(~per_frame)[0])
    count = int((~finite[k]).sum())
    raise InputError(f"sequence {sequence!r}, array {array!r}: {count} NaN or infinite value(s); rebuild the store "
                     "from its raw data (a damaged store cannot be used for training or prediction)",
                     path=store, frame=first_frame + k)
