"""Nearest-timestamp matching of one stream's samples to another's, shared by every reader that pairs streams.

One rule everywhere, so the same stamps pair the same way whichever reader built the store: each query
takes the nearest sample; at an equal distance the earlier sample wins (among equal stamps, the first
given); a sample farther than the tolerance (or a NaN time) is no match, -1.
"""

from __future__ import annotations

import numpy as np


def match_nearest(query: np.ndarray, t: np.ndarray, tol: float) -> np.ndarray:
    """Index into ``t`` (sorted or not) of the sample nearest each ``query`` time, -1 where none is within
    ``tol`` (inclusive); int64, one per query."""
    query, t = np.asarray(query), np.asarray(t)
    if len(t) == 0:
        return np.full(len(query), -1, dtype=np.int64)
    order = np.argsort(t, kind="stable")
    s = t[order]
    right = np.clip(np.searchsorted(s, query), 0, len(s) - 1)
    left = np.clip(right - 1, 0, len(s) - 1)
    pick = order[np.where(np.abs(s[left] - query) <= np.abs(s[right] - query), left, right)]
    return np.where(np.abs(t[pick] - query) <= tol, pick, -1).astype(np.int64)
