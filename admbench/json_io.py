"""Strict JSON for every file admbench writes: a non-finite float is written as ``null``, never a bare ``NaN``.

Python's `json` writes ``NaN`` / ``Infinity`` by default, which no strict parser (``jq``, JavaScript, most
JSON libraries) accepts. Every JSON writer goes through `dumps`, so a missing value (a drift without any
100 m segment, a diverged loss) reads as ``null`` everywhere, and a value `finite_json` did not clean is an
error at write time instead of a file that only Python can read.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any


def finite_json(obj: Any) -> Any:
    """A copy of ``obj`` with every non-finite float (also numpy's) replaced by None; numpy scalars and
    arrays become plain Python numbers and lists. Other objects are returned as they are."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, (str, int, bool)) or obj is None:
        return obj
    if isinstance(obj, Mapping):
        return {k: finite_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_json(v) for v in obj]
    tolist = getattr(obj, "tolist", None)   # numpy scalars and arrays, without importing numpy here
    if callable(tolist) and type(obj).__module__ == "numpy":
        return finite_json(tolist())
    return obj


def dumps(obj: Any, **kwargs: Any) -> str:
    """`json.dumps` of `finite_json(obj)` with ``allow_nan=False`` (other keyword arguments as json's)."""
    return json.dumps(finite_json(obj), allow_nan=False, **kwargs)
