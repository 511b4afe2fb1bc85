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


#: Every spelling of a sequence option the README and docs/conventions.md document.
DOCUMENTED = {"--sequences", "-s", "--seq", "--sequence", "--train-sequences", "--val-sequences", "--test-sequences"}
#: Older spellings: they work, hidden from --help.
HIDDEN = {"--seq", "--sequence"}
#: Older split spellings kept by one command only (hidden too).
OLD_SPLITS = {"admbench experiment routing": {"--train", "--test"}}
#: The commands that choose among a dataset's sequences (each takes -s/--sequences).
SELECTING = {"admbench eval", "admbench predict", "admbench synth kitti", "admbench preprocess kitti",
             "admbench baseline kiss-icp", "admbench view", "admbench benchmark robustness"}
#: The commands that split sequences into training and held-out ones, and their option names.
SPLITTING = {"admbench train": {"--train-sequences", "--val-sequences"},
             "admbench experiment routing": {"--train-sequences", "--test-sequences"},
             "admbench experiment learning-curve": {"--train-sequences", "--test-sequences"}}


def _spellings(p) -> list[str]:
    return list(getattr(p, "opts", [])) + list(getattr(p, "secondary_opts", []))


def _is_sequence_option(path: str, p) -> bool:
    """An option about sequences: its name or a spelling says so, or it is one of the old split words."""
    words = [p.name or "", *_spellings(p)]
    return any("seq" in w.lower() for w in words) or bool(set(_spellings(p)) & OLD_SPLITS.get(path, set()))


def test_every_command_spells_sequence_options_as_documented():
    seen = {}
    for path, cmd in _commands(typer.main.get_command(app)):
        options = [p for p in cmd.params if p.param_type_name == "option" and _is_sequence_option(path, p)]
        spelled = {s for p in options for s in _spellings(p)}
        allowed = DOCUMENTED | OLD_SPLITS.get(path, set())
        assert spelled <= allowed, f"{path}: undocumented sequence option(s) {sorted(spelled - allowed)}"
        for p in options:
            old = set(_spellings(p)) & (HIDDEN | OLD_SPLITS.get(path, set()))
            assert not old or p.hidden, f"{path}: older spelling {sorted(old)} shown in --help"
        if spelled:
            seen[path] = spelled
    for path in SELECTING:
        assert {"--sequences", "-s", "--seq", "--sequence"} <= seen.get(path, set()), (path, seen.get(path))
        sequences = [p for p in _commands_by_path()[path].params if "--sequences" in _spellings(p)]
        assert len(sequences) == 1 and "-s" in sequences[0].opts and not sequences[0].hidden, path
    for path, split in SPLITTING.items():
        assert split <= seen.get(path, set()), (path, seen.get(path))
        assert "--sequences" not in seen[path], path
    assert set(seen) == SELECTING | set(SPLITTING), f"sequence options in other commands: {set(seen)}"


def _commands_by_path():
    return dict(_commands(typer.main.get_command(app)))


def test_the_walk_catches_an_undocumented_spelling():
    """The walk above fails on a command that spells its sequences another way (the test can fail)."""
    import click

    bad = click.Command("x", params=[click.Option(["--seqs"])])
    p = bad.params[0]
    assert _is_sequence_option("admbench x", p) and not set(_spellings(p)) <= DOCUMENTED


def test_every_spelling_of_sequences_reaches_predict(monkeypatch, tmp_path, capsys):
    import admbench.predict.run as run

    got = []
    monkeypatch.setattr(run, "run_prediction", lambda ckpt, stores, out, **kw: got.append(kw["sequences"]) or [])
    ckpt = tmp_path / "c.pt"
    ckpt.write_bytes(b"x")
    for spelling in (["-s", "a,c"], ["--sequences", "a", "--sequences", "c"], ["--seq", "a,c"],
                     ["--sequence", "a", "--sequence", "c"]):
        assert main(["predict", str(ckpt), str(tmp_path), str(tmp_path / "o"), *spelling]) == 0
    assert got == [["a", "c"]] * 4
    err = capsys.readouterr().err
    assert "note: --seq is now --sequences" in err and "note: --sequence is now --sequences" in err


def test_routing_takes_the_split_names_and_the_old_train_test(monkeypatch, tmp_path, capsys):
    import admbench.experiments.routing as routing

    got = []
    monkeypatch.setattr(routing, "run_routing_experiment",
                        lambda store, out, **kw: got.append((kw["train_sequences"], kw["test_sequences"]))
                        or {"plot": "p"})
    base = ["experiment", "routing", str(tmp_path / "s.zarr"), str(tmp_path / "out")]
    assert main(base + ["--train-sequences", "00,01", "--test-sequences", "05"]) == 0
    assert "note:" not in capsys.readouterr().err
    assert main(base + ["--train", "00,01", "--test", "05"]) == 0
    assert "note: --train is now --train-sequences" in capsys.readouterr().err
    assert got == [(["00", "01"], ["05"])] * 2
    assert main(base + ["--test-sequences", "05"]) == 2          # no such store: no split to default to
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --train-sequences: give at least one sequence name (comma list, e.g. 00,01,02)")
    assert "marks no sequence as train" in err
    from tests.train.fake_store import make_fake_store

    store = make_fake_store(tmp_path / "split.zarr", {"00": "train", "01": "train", "05": "test"}, frames=12)
    assert main(["experiment", "routing", str(store), str(tmp_path / "out2")]) == 0    # the help's first example
    assert got[-1] == (["00", "01"], ["05"])                                            # the store's own splits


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
    from admbench.preprocess.transforms import camera, lidar
    from admbench.store.format import DEFAULT_SHARD_FRAMES

    assert lidar.DEFAULTS == defaults.LIDAR and camera.DEFAULTS == defaults.RGB
    assert DEFAULT_SHARD_FRAMES == defaults.SHARD_FRAMES == cli.SHARD.default
    shown = {"height": cli.LIDAR_H, "width": cli.LIDAR_W, "fov_up_deg": cli.FOV_UP, "fov_down_deg": cli.FOV_DOWN,
             "min_range": cli.MIN_RANGE, "max_range": cli.MAX_RANGE, "max_depth_jump": cli.DEPTH_JUMP}
    assert {k: o.default for k, o in shown.items()} == lidar.DEFAULTS
    assert (cli.RGB_H.default, cli.RGB_W.default) == (camera.DEFAULTS["height"], camera.DEFAULTS["width"])
