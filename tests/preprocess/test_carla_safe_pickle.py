"""Safe unpickling: numpy data loads, anything that could run code is refused before it runs."""

from __future__ import annotations

import os
import pickle
from collections import OrderedDict

import numpy as np
import pytest

from admbench.errors import InputError
from admbench.preprocess.readers.safe_pickle import safe_load, safe_loads


class _RunsACommand:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


@pytest.mark.parametrize("protocol", [2, 4, 5])
def test_numpy_containers_round_trip(protocol):
    data = {"imu": {"acc": np.arange(12.0).reshape(4, 3), "timestamp": np.linspace(0, 1, 4)},
            "pts": np.ones((5, 4), np.float32), "tags": np.array([1, 4, 10], np.uint32),
            "n": 3, "x": 1.5, "name": "Town01", "flags": {1, 2}, "t": (1, 2), "od": OrderedDict(a=1),
            "scalar": np.float64(2.5), "raw": b"\x00\x01"}
    out = safe_loads(pickle.dumps(data, protocol=protocol))
    assert out.keys() == data.keys()
    np.testing.assert_array_equal(out["imu"]["acc"], data["imu"]["acc"])
    assert out["pts"].dtype == np.float32 and out["tags"].dtype == np.uint32
    assert out["scalar"] == 2.5 and out["flags"] == {1, 2} and out["raw"] == b"\x00\x01"


def test_malicious_pickle_is_refused_and_never_runs(tmp_path):
    marker = tmp_path / "pwned"
    path = tmp_path / "common_data.pkl"
    path.write_bytes(pickle.dumps({"imu": _RunsACommand(marker)}))
    # sanity: plain pickle really would run the command
    pickle.loads(pickle.dumps(_RunsACommand(tmp_path / "control")))
    assert (tmp_path / "control").exists()
    with pytest.raises(InputError) as err:
        safe_load(path)
    assert not marker.exists()
    msg = str(err.value)
    assert "system" in msg and str(path) in msg and "refusing" in msg


def test_arbitrary_class_is_named_in_the_refusal():
    with pytest.raises(InputError, match=r"collections\.Counter"):
        from collections import Counter

        safe_loads(pickle.dumps(Counter("aab")))


def test_object_array_elements_are_checked_too(tmp_path):
    arr = np.empty(1, dtype=object)
    arr[0] = _RunsACommand(tmp_path / "x")
    with pytest.raises(InputError, match="system"):
        safe_loads(pickle.dumps(arr))
    assert not (tmp_path / "x").exists()


def test_truncated_pickle_is_a_clear_input_error(tmp_path):
    path = tmp_path / "0.pkl"
    path.write_bytes(pickle.dumps(np.zeros((10, 4), np.float32))[:40])
    with pytest.raises(InputError, match="not a readable pickle") as err:
        safe_load(path)
    assert str(path) in str(err.value)
