"""`admbench preprocess carla-loc` and `admbench inspect --check` on a fake CARLA-Loc tree."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from carla_fake_town import make_fake_carla  # noqa: E402

from admbench.cli.main import main  # noqa: E402
from admbench.store import open_store  # noqa: E402


def test_cli_builds_a_store_that_passes_inspect_check(tmp_path, capsys):
    raw = make_fake_carla(tmp_path / "raw", towns=("Town03", "Town05"))
    out = tmp_path / "c.zarr"
    rc = main(["preprocess", "carla-loc", str(raw), "--out", str(out), "--rgb-height", "6", "--rgb-width", "8",
               "--radar-resolution", "2", "--no-progress", "-j", "1"])
    err = capsys.readouterr().err
    assert rc == 0 and "Town03/common_data.pkl: {imu{acc(210,3)float64" in err
    assert main(["inspect", str(out), "--check"]) == 0
    store = open_store(out)
    assert store["Town03/ClearNoon/static"].arrays["radar_bev"].shape == (20, 3, 50, 32)
    assert store.attrs["params"]["lidar"]["height"] == 16 and store.attrs["params"]["lidar"]["width"] == 180
    assert store.attrs["provenance"]["splits"] == {"train": ["Town03/ClearNoon/static"],
                                                   "test": ["Town05/ClearNoon/static"]}


def test_cli_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys):
    raw = make_fake_carla(tmp_path / "raw", towns=("Town01",))
    out = tmp_path / "c.zarr"
    rc = main(["preprocess", "carla-loc", str(raw), "--out", str(out), "--radar-dir", "radar_front"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and err[-1].startswith("error: ") and "--radar-dir NAME" in err[-1]
    assert not out.exists()
    assert main(["preprocess", "carla-loc", str(raw), "--out", str(out), "--key", "gt_location"]) == 2
    assert "FIELD=NAME" in capsys.readouterr().err
