"""Shared test fixtures: the real KITTI samples committed under tests/data (see tests/data/README.md)."""

from __future__ import annotations

import lzma
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data"


def unpack_real_data(dest: Path) -> Path:
    """Copy tests/data to ``dest`` with every ``*.xz`` file decompressed beside it (the scans are stored xz'd)."""
    shutil.copytree(DATA, dest)
    for packed in sorted(dest.rglob("*.xz")):
        packed.with_suffix("").write_bytes(lzma.decompress(packed.read_bytes()))
        packed.unlink()
    return dest


@pytest.fixture(scope="session")
def real_fixtures(tmp_path_factory) -> Path:
    """Root of the real KITTI samples, laid out as the original datasets (scans decompressed)."""
    return unpack_real_data(tmp_path_factory.mktemp("real") / "data")
