"""--resume with files of the run changed after it: a metrics.jsonl row of the resumed epoch comes back from the
copy the checkpoint holds, a row whose epoch is not a positive integer is damaged (dropped when it is the last
line), and a marker of another kind is refused (resumed, the run would stay marked, and replaceable, as that)."""

import json
import logging

import pytest

from tests.train.fake_store import make_fake_store
from tests.train.test_run_folders import train


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("s") / "fake.zarr", frames=24)


@pytest.fixture(scope="module")
def trained(store, tmp_path_factory):
    run = tmp_path_factory.mktemp("r") / "run"
    train(store, run)
    return run


def _changed(row: str, change: str) -> str:
    if change == "value":
        return row.replace('"loss": ', '"loss": 1e308, "x": ', 1).replace(', "x": ', ', "loss/was": ', 1)
    if change == "nan":
        return row.replace('"step": ', '"step": NaN, "y": ', 1)
    return row.replace('"epoch": 1', {"inf": '"epoch": Infinity', "negative": '"epoch": -1e39',
                                       "fraction": '"epoch": 1.5', "text": '"epoch": "1"'}[change], 1)


@pytest.mark.parametrize("change", ["value", "nan", "inf", "negative", "fraction", "text"])
def test_a_changed_row_of_the_resumed_epoch_comes_back_from_its_checkpoint(store, trained, tmp_path, change,
                                                                           caplog):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(trained, run)
    path = run / "metrics.jsonl"
    original = json.loads(path.read_text())
    path.write_text(_changed(path.read_text(), change))
    assert path.read_text() != json.dumps(original) + "\n"
    with caplog.at_level(logging.WARNING):
        res = train(store, run, resume=True, epochs=2)
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    assert [r["epoch"] for r in rows] == [1, 2] == [r["epoch"] for r in res.history]
    assert json.dumps(rows[0]) == json.dumps(original)
    assert any("restored from its checkpoint" in r.getMessage() for r in caplog.records)


def test_a_row_with_a_damaged_epoch_before_the_last_is_an_error(store, trained, tmp_path):
    import shutil

    from admbench.errors import AdmbenchError

    run = tmp_path / "run"
    shutil.copytree(trained, run)
    path = run / "metrics.jsonl"
    row = path.read_text()
    path.write_text(_changed(row, "inf") + row)
    with pytest.raises(AdmbenchError, match=r"metrics.jsonl: line 1 is not a metrics row"):
        train(store, run, resume=True, epochs=2)


@pytest.mark.parametrize("kind", ["predictions", "store", "rum", "seed-set"])
def test_a_run_whose_marker_names_another_kind_is_not_resumed(store, trained, tmp_path, kind):
    import shutil

    from admbench.ownership import MARKER
    from admbench.train.run_folder import RunFolderError

    run = tmp_path / "run"
    shutil.copytree(trained, run)
    marker = json.loads((run / MARKER).read_text())
    (run / MARKER).write_text(json.dumps({**marker, "admbench_output": kind}))
    before = (run / "metrics.jsonl").read_text()
    with pytest.raises(RunFolderError, match=f"^{run}"):
        train(store, run, resume=True, epochs=2)
    assert (run / "metrics.jsonl").read_text() == before and not (run / "checkpoints" / "epoch_0002.pt").exists()
