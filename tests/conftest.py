"""Shared test fixtures: the real KITTI samples committed under tests/data (see tests/data/README.md).

The suite runs on pytest-xdist workers (pyproject's addopts: one per core, at most 4). Each worker gets an
equal share of the cores as its torch/OpenMP thread count, set here before torch is imported, so workers do
not oversubscribe the machine and the commands tests start in subprocesses use the same count."""

from __future__ import annotations

import lzma
import os
import shutil
from pathlib import Path


def _share_cores_between_workers() -> None:
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    if workers > 1 and "OMP_NUM_THREADS" not in os.environ:
        os.environ["OMP_NUM_THREADS"] = str(max(1, (os.cpu_count() or 1) // workers))


_share_cores_between_workers()

import pytest  # noqa: E402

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
