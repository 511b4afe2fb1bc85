"""`--runs`: run folders and seed sets become rows, runs that differ only in the seed are one row, `--seeds`
keeps the seeds asked for (and says which are missing), and a folder that is not a run is refused."""

from __future__ import annotations

import pytest
import yaml

from admbench.benchmark.runs import learned_methods
from admbench.errors import AdmbenchError
from admbench.ownership import write_marker
from admbench.seed_sets import write_seed_set


def _run(folder, seed: int, sensors: str = "LIO"):
    write_marker(folder, "run")
    (folder / "config.yaml").write_text(yaml.safe_dump({"model": {"sensors": sensors},
                                                        "train": {"seed": seed, "window": 4}}))
    (folder / "checkpoints").mkdir()
    (folder / "checkpoints" / "epoch_0001.pt").write_bytes(b"weights")
    (folder / "checkpoints" / "latest").write_text("epoch_0001.pt")
    return folder


def test_runs_differing_only_in_seed_are_one_method(tmp_path):
    a, b = _run(tmp_path / "lio-a", 0), _run(tmp_path / "lio-b", 1)
    other = _run(tmp_path / "lvio", 0, "LVIO")
    said = []
    rows = learned_methods([a, b, other], None, said.append)
    assert [r.replicates for r in rows] == [("seed-0", "seed-1"), ("seed-0",)]
    assert rows[0].sensors == ("lidar", "imu") and rows[1].sensors == ("lidar", "rgb", "imu")
    assert rows[0].key == "adm-lio-a+lio-b" and not said
    rows = learned_methods([a, b], [1, 2], said.append)
    assert rows[0].replicates == ("seed-1",)
    assert said == ["note: lio-a+lio-b has no training seed 2 (trained: 0, 1); using 1"]
    with pytest.raises(AdmbenchError, match="none of the seeds asked for is trained"):
        learned_methods([a, b], [5], said.append)


def test_a_seed_set_gives_its_finished_seeds(tmp_path):
    root = tmp_path / "set"
    for s in (0, 1, 2):
        _run(root / f"seed-{s}", s)
    write_seed_set(root, [0, 1, 2], complete=[0, 2])
    (row,) = learned_methods([root], None, print)
    assert row.replicates == ("seed-0", "seed-2")
    assert row.checkpoints["seed-2"] == root / "seed-2" / "checkpoints" / "epoch_0001.pt"


def test_a_folder_that_is_not_a_run_is_refused(tmp_path):
    (tmp_path / "mine").mkdir()
    with pytest.raises(AdmbenchError, match="mine: not an admbench training run"):
        learned_methods([tmp_path / "mine"], None, print)
    with pytest.raises(AdmbenchError, match="nowhere: no such folder"):
        learned_methods([tmp_path / "nowhere"], None, print)
