"""The demo's results spec maps the tables' own columns (their layouts) to the demo's sequences, and loads."""

from admbench.demo import DemoSettings
from admbench.demo_spec import METHOD, write_results_spec
from admbench.eval.tables import LAYOUTS, load_spec


def test_spec_columns_are_the_layouts_columns_on_the_demos_sequences(tmp_path):
    s = DemoSettings.quick()                               # one held-out KITTI drive: 05
    carla = ["Town05/ClearNoon/static", "Town05/FoggyNoon/dynamic"]
    path = write_results_spec(tmp_path, s, tmp_path / "predictions" / "kitti", tmp_path / "predictions" / "carla",
                              carla)
    spec = load_spec(path)
    rows = {(r["table"], r["method"]): r for r in spec["rows"]}
    kitti = rows[("kitti_drift", METHOD)]["sequences"]
    assert list(kitti) == [c for c in LAYOUTS["kitti_drift"].columns if c in LAYOUTS["kitti_drift"].sequences]
    assert set(kitti.values()) == {"05"}                   # a column the demo lacks scores its first drive
    assert rows[("kitti_drift", "constant velocity")]["group"] == "Baselines"
    assert {r.get("data") for r in spec["rows"]} == {"synthetic"}   # never one group with the paper's (real) rows
    for table in ("carla_ate", "rpe"):
        assert rows[(table, METHOD)]["sequences"] == {"CN(S)": carla[0], "FN(D)": carla[1]}
        assert rows[(table, METHOD)]["config"] == s.pretrain_sensors
    assert rows[("kitti_drift", METHOD)]["predictions"] == str(tmp_path / "predictions" / "kitti" / "trajectories")
