"""One CLI vocabulary: `--sequences` comma lists (`-s`) everywhere, older spellings with a notice, option
defaults taken from the library's own defaults."""

from __future__ import annotations

import json

import typer.main

from admbench import defaults
from admbench.cli.main import app, main
from admbench.eval.trajectory_io import write_kitti


def _commands(cmd, path: str = "admbench"):
    if hasattr(cmd, "commands"):
        for name, sub in cmd.commands.items():
            yield from _commands(sub, f"{path} {name}")
    else:
        yield path, cmd


def test_short_s_means_sequences_in_every_command():
    seen = []
    for path, cmd in _commands(typer.main.get_command(app)):
        for p in cmd.params:
            if "-s" in getattr(p, "opts", []) + getattr(p, "secondary_opts", []):
                assert p.name == "sequences" and "--sequences" in p.opts, (path, p.opts)
                seen.append(path)
    assert {"admbench eval", "admbench synth kitti", "admbench preprocess kitti",
            "admbench baseline kiss-icp"} <= set(seen)


def test_eval_takes_a_comma_list_and_the_old_repeated_seq_with_a_notice(tmp_path, capsys):
    import numpy as np

    poses = np.tile(np.eye(4), (5, 1, 1))
    poses[:, 2, 3] = np.arange(5.0)
    for seq in ("05", "07", "10"):
        write_kitti(tmp_path / "gt" / f"{seq}.txt", poses)
        write_kitti(tmp_path / "pred" / f"{seq}.txt", poses)
    new, old = tmp_path / "new.json", tmp_path / "old.json"
    assert main(["eval", str(tmp_path / "pred"), "--gt", str(tmp_path / "gt"), "-s", "05,10", "--json", str(new)]) == 0
    assert "note:" not in capsys.readouterr().err
    assert main(["eval", str(tmp_path / "pred"), "--gt", str(tmp_path / "gt"), "--seq", "05", "--seq", "10",
                 "--json", str(old)]) == 0
    assert "note: --seq is now --sequences 05,07" in capsys.readouterr().err
    assert list(json.loads(new.read_text())["sequences"]) == ["05", "10"]
    assert json.loads(new.read_text())["sequences"] == json.loads(old.read_text())["sequences"]


def test_synth_takes_a_comma_list_and_the_old_sequence_with_a_notice(tmp_path, capsys):
    args = ["--frames", "2", "--image-size", "32x16", "--lidar-beams", "4", "--lidar-columns", "32", "--workers", "1",
            "--no-progress", "--no-shadows"]
    assert main(["synth", "kitti", str(tmp_path / "a"), "--sequences", "00,05", *args]) == 0
    assert sorted(p.name for p in (tmp_path / "a/odometry/dataset/sequences").iterdir()) == ["00", "05"]
    capsys.readouterr()
    assert main(["synth", "kitti", str(tmp_path / "b"), "--sequence", "05", *args]) == 0
    assert "note: --sequence is now --sequences" in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "b/odometry/dataset/sequences").iterdir()) == ["05"]


def test_preprocess_option_defaults_are_the_library_defaults():
    from admbench.cli import preprocess as cli
    from admbench.preprocess import camera, lidar
    from admbench.store.format import DEFAULT_SHARD_FRAMES

    assert lidar.DEFAULTS == defaults.LIDAR and camera.DEFAULTS == defaults.RGB
    assert DEFAULT_SHARD_FRAMES == defaults.SHARD_FRAMES == cli.SHARD.default
    shown = {"height": cli.LIDAR_H, "width": cli.LIDAR_W, "fov_up_deg": cli.FOV_UP, "fov_down_deg": cli.FOV_DOWN,
             "min_range": cli.MIN_RANGE, "max_range": cli.MAX_RANGE, "max_depth_jump": cli.DEPTH_JUMP}
    assert {k: o.default for k, o in shown.items()} == lidar.DEFAULTS
    assert (cli.RGB_H.default, cli.RGB_W.default) == (camera.DEFAULTS["height"], camera.DEFAULTS["width"])
