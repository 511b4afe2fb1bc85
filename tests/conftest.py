"""Shared test fixtures: the real KITTI samples in ../shared/fixtures (used when present)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _fixtures_root() -> Path | None:
    env = os.environ.get("ADMBENCH_FIXTURES")
    for cand in ([Path(env)] if env else []) + [REPO.parent / "shared" / "fixtures"]:
        if cand.is_dir():
            return cand
    return None


@pytest.fixture(scope="session")
def real_fixtures() -> Path:
    """Root of the real KITTI fixture data; tests needing it are skipped, visibly, without it."""
    root = _fixtures_root()
    if root is None:
        pytest.skip("real KITTI fixtures not found (set ADMBENCH_FIXTURES or provide ../shared/fixtures)")
    return root
