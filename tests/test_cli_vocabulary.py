"""One CLI vocabulary: the table in docs/conventions.md ("Command-line vocabulary") is read here and every
command's options are walked against it (`-o/--out` on every command that writes, `-q/--quiet`, `-s/--sequences`,
`--device auto`, ...); `--sequences` comma lists (`-s`) everywhere, older spellings with a notice, option
defaults taken from the library's own defaults."""

from __future__ import annotations

import inspect
import json
import re
from dataclasses import dataclass
from pathlib import Path

import pytest
import typer.main
from typer.testing import CliRunner

from admbench import defaults
from admbench.cli.main import app, main
from admbench.eval.trajectory_io import write_kitti

DOC = Path(__file__).resolve().parents[1] / "docs" / "conventions.md"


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


@dataclass(frozen=True)
class Row:
    """One row of the vocabulary table: the spellings of an idea, its older (hidden) spellings, its commands."""

    idea: str
    words: tuple[str, ...]            # the `code` words of the idea's cell (sensors: the names and sets)
    spellings: frozenset[str]         # `-o/--out` -> {-o, --out}
    older: frozenset[str]             # older option spellings
    positional: frozenset[str]        # older spellings as an argument (its metavar, `OUT`)
    commands: frozenset[str]          # `admbench predict`, ...


def _code(text: str) -> list[str]:
    return re.findall(r"`([^`]+)`", text)


def _cells(line: str) -> list[str]:
    """A Markdown table row's cells (`\\|` is a `|` inside a cell)."""
    return [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]


def vocabulary_table(text: str) -> dict[str, Row]:
    """The rows of the table under `## Command-line vocabulary`, by idea (the idea cell's words before `:`)."""
    section = text.split("\n## Command-line vocabulary\n", 1)[1].split("\n## ", 1)[0]
    header, rule, *lines = [line for line in section.splitlines() if line.startswith("|")]
    assert _cells(header) == ["idea", "spelling", "older spellings (hidden, still accepted)", "commands"], header
    assert set(rule) <= set("|-"), rule
    rows = {}
    for line in lines:
        idea, spelling, older, commands = _cells(line)
        name = idea.split(":")[0].strip()
        rows[name] = Row(name, tuple(_code(idea)), frozenset(_code(spelling)[0].split()[0].split("/")),
                         frozenset(w for w in _code(older) if w.startswith("-")),
                         frozenset(w for w in _code(older) if not w.startswith("-")),
                         frozenset(f"admbench {c}" for c in _code(commands) if not c.startswith("-")))
    return rows


def read_only_commands(text: str) -> set[str]:
    """The commands the doc names as writing nothing (the sentence after the table)."""
    sentence = text.split("Read-only commands", 1)[1].split(".", 1)[0]
    return {f"admbench {c}" for c in _code(sentence) if not c.startswith("-")}


TABLE = vocabulary_table(DOC.read_text())
READ_ONLY = read_only_commands(DOC.read_text())

#: The commands that choose among a dataset's sequences (each takes -s/--sequences): the table's row.
SELECTING = set(TABLE["sequences"].commands)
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
        assert main(["predict", str(ckpt), str(tmp_path), "-o", str(tmp_path / "o"), *spelling]) == 0
    assert got == [["a", "c"]] * 4
    err = capsys.readouterr().err
    assert "note: --seq is now --sequences" in err and "note: --sequence is now --sequences" in err


def test_routing_takes_the_split_names_and_the_old_train_test(monkeypatch, tmp_path, capsys):
    import admbench.experiments.routing as routing

    got = []
    monkeypatch.setattr(routing, "run_routing_experiment",
                        lambda store, out, **kw: got.append((kw["train_sequences"], kw["test_sequences"]))
                        or {"plot": "p"})
    base = ["experiment", "routing", str(tmp_path / "s.zarr"), "-o", str(tmp_path / "out")]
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
    assert main(["experiment", "routing", str(store), "-o", str(tmp_path / "out2")]) == 0   # the help's example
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
    args = ["--frames", "2", "--image-size", "32x16", "--lidar-beams", "4", "--lidar-columns", "32", "-j", "1", "-q",
            "--no-shadows"]
    assert main(["synth", "kitti", "-o", str(tmp_path / "a"), "--sequences", "00,05", *args]) == 0
    assert sorted(p.name for p in (tmp_path / "a/odometry/dataset/sequences").iterdir()) == ["00", "05"]
    capsys.readouterr()
    assert main(["synth", "kitti", "-o", str(tmp_path / "b"), "--sequence", "05", *args]) == 0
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


def _is(*names: str, spellings: tuple[str, ...] = (), part: str | None = None):
    def match(p) -> bool:
        words = [p.name or "", *_spellings(p)]
        return (p.name in names or bool(set(_spellings(p)) & set(spellings))
                or (part is not None and any(part in w for w in words)))
    return match


#: How an option of each idea is recognised, whatever its spelling (a new idea in the table needs one here).
IDEAS = {
    "output": _is("out", "legacy_out", "output", spellings=("-o", "--out", "--output")),
    "quiet": _is("quiet", "progress", spellings=("-q", "--quiet", "--progress", "--no-progress", "--silent")),
    "sequences": _is("sequences", "seq", "sequence"),
    "device": _is("device", spellings=("--device",)),
    "degrade span": _is("degrade_span", "span", part="span"),
    "sensors": _is("sensors", spellings=("--sensors",)),
    "workers": _is("workers", "jobs", spellings=("-j", "--workers", "--jobs")),
    "overwrite": _is("overwrite", "force", spellings=("--overwrite", "--force")),
    "resume": _is("resume", spellings=("--resume",)),
}

COMMANDS = _commands_by_path()


def spelling_problems(row: Row, path: str, cmd) -> list[str]:
    """Why ``cmd`` does not spell ``row``'s idea as the table says (empty: it does)."""
    problems = []
    params = [p for p in cmd.params if IDEAS[row.idea](p)]
    shown = [p for p in params if not p.hidden]
    allowed = row.spellings | {f"--no-{s[2:]}" for s in row.spellings if s.startswith("--")}
    for p in shown:
        if p.param_type_name == "argument":
            problems.append(f"{path}: {row.idea} is the argument {p.name.upper()}; spell it "
                            f"{'/'.join(sorted(row.spellings))}")
        elif not row.spellings <= set(_spellings(p)) or not set(_spellings(p)) <= allowed:
            problems.append(f"{path}: {row.idea} spelled {'/'.join(_spellings(p))}, the table says "
                            f"{'/'.join(sorted(row.spellings))}")
    for p in params:
        if p.hidden and p.param_type_name == "argument" and (p.metavar or p.name.upper()) not in row.positional:
            problems.append(f"{path}: hidden argument {p.name} is no older spelling of {row.idea} in the table")
        if p.hidden and p.param_type_name == "option" and not set(_spellings(p)) <= row.older:
            problems.append(f"{path}: hidden {'/'.join(_spellings(p))} is no older spelling of {row.idea} in the "
                            "table")
    if path in row.commands and len(shown) != 1:
        problems.append(f"{path}: the table lists it under {row.idea}, it has {len(shown)} such option(s)")
    if path not in row.commands and shown:
        problems.append(f"{path}: has a {row.idea} option, the table does not list it under {row.idea}")
    return problems


#: Checks that fail until a file another change owns is updated (strict: they fail the suite once they pass).
PENDING: dict[tuple[str, str], str] = {}

CHECKS = [(idea, path) for idea, row in TABLE.items() for path, cmd in COMMANDS.items()
          if idea in IDEAS and (path in row.commands or any(IDEAS[idea](p) for p in cmd.params))]


def test_the_table_parses_and_names_commands_that_exist():
    assert set(TABLE) == set(IDEAS), "a row of docs/conventions.md without a recogniser in IDEAS here, or back"
    for row in TABLE.values():
        assert row.spellings and row.commands, row
        assert row.commands <= set(COMMANDS), f"{row.idea}: no such command {sorted(row.commands - set(COMMANDS))}"
    assert TABLE["output"].spellings == {"-o", "--out"} and TABLE["quiet"].spellings == {"-q", "--quiet"}
    assert TABLE["degrade span"].older == {"--span"} and TABLE["output"].positional == {"OUT"}
    assert {"admbench inspect", "admbench runs list", "admbench runs compare"} <= READ_ONLY


@pytest.mark.parametrize("idea, path", [
    pytest.param(idea, path, marks=pytest.mark.xfail(strict=True, reason=PENDING[idea, path]))
    if (idea, path) in PENDING else (idea, path) for idea, path in CHECKS], ids=[f"{i}-{p[9:]}" for i, p in CHECKS])
def test_each_idea_is_spelled_as_the_table_says(idea, path):
    assert not spelling_problems(TABLE[idea], path, COMMANDS[path])


def test_every_command_that_writes_has_out():
    writers = set(COMMANDS) - READ_ONLY
    assert writers == set(TABLE["output"].commands), (f"commands that write but are not in the output row: "
                                                      f"{sorted(writers - TABLE['output'].commands)} (or add a "
                                                      "command that only reads to the read-only sentence)")
    for path in writers:
        assert any({"-o", "--out"} <= set(_spellings(p)) and not p.hidden for p in COMMANDS[path].params), path


def test_the_walk_catches_other_spellings():
    """The walk fails on a positional output, `--output`, a shown `--span` and an undocumented hidden alias."""
    bad = typer.Typer()

    @bad.command()
    def x(out: str = typer.Argument(...), span: int = typer.Option(1, "--span"),
          quiet: bool = typer.Option(False, "--quiet", "-q", "--silent"),
          workers: int = typer.Option(1, "--workers", "-j"), jobs: int = typer.Option(1, "--jobs", hidden=True)):
        """x"""

    cmd = typer.main.get_command(bad)
    said = {idea: spelling_problems(TABLE[idea], "admbench x", cmd) for idea in ("output", "degrade span", "quiet",
                                                                               "workers")}
    assert "is the argument OUT" in said["output"][0]
    assert "spelled --span" in said["degrade span"][0]
    assert "spelled --quiet/-q/--silent" in said["quiet"][0]
    assert "hidden --jobs is no older spelling" in said["workers"][0]
    assert all("does not list it" in problems[-1] for problems in said.values())


@pytest.mark.parametrize("path", sorted(TABLE["device"].commands), ids=lambda p: p[9:])
def test_device_defaults_to_auto(path):
    from admbench.config.fields import default_of
    from admbench.config.options import SETTING
    from admbench.config.train import TrainConfig

    (device,) = [p for p in COMMANDS[path].params if p.name == "device"]
    declared = inspect.signature(COMMANDS[path].callback).parameters["device"].default
    setting = getattr(declared, SETTING, None)
    takes_the_config = device.default is None and setting == (TrainConfig, "device", True)   # train: train.device
    assert device.default == "auto" or (takes_the_config and default_of(TrainConfig, "device") == "auto"), \
        f"{path} --device defaults to {device.default!r}"


def test_sensors_are_named_as_the_table_says():
    from admbench.sensor_sets import SENSOR_SETS, SENSORS

    words = TABLE["sensors"].words
    assert [w for w in words if w.islower()] == list(SENSORS)
    assert [w for w in words if w.isupper()] == list(SENSOR_SETS)
    for path in TABLE["sensors"].commands:
        (option,) = [p for p in COMMANDS[path].params if p.name == "sensors"]
        default = option.default
        assert default in SENSOR_SETS or set(default.split(",")) <= set(SENSORS), (path, default)


@pytest.mark.parametrize("path", sorted(COMMANDS), ids=lambda p: p[9:])
def test_help_shows_flags_as_flags_and_marks_what_is_required(path):
    result = CliRunner().invoke(app, [*path.split()[1:], "--help"], prog_name="admbench")
    assert result.exit_code == 0, result.output
    assert "<bool>" not in result.output, f"{path} --help shows a flag as taking a value"
    required = [p for p in COMMANDS[path].params if p.required and not getattr(p, "hidden", False)]
    assert result.output.count("[required]") == len(required), (path, [p.name for p in required])
    assert "{legacy_out}" not in result.output and "[OUT]" not in result.output   # hidden from the usage line too


def test_older_output_and_span_spellings_fill_the_new_ones(monkeypatch, tmp_path, capsys):
    import admbench.experiments.routing as routing
    import admbench.predict.run as run

    got = []
    monkeypatch.setattr(run, "run_prediction", lambda ckpt, stores, out, **kw: got.append(out) or [])
    monkeypatch.setattr(routing, "run_routing_experiment",
                        lambda store, out, **kw: got.append((out, kw["setup"].span)) or {"plot": "p"})
    ckpt = tmp_path / "c.pt"
    ckpt.write_bytes(b"x")
    assert main(["predict", str(ckpt), str(tmp_path), "-o", str(tmp_path / "new")]) == 0
    assert "note:" not in capsys.readouterr().err
    assert main(["predict", str(ckpt), str(tmp_path), str(tmp_path / "old"), "-s", "05"]) == 0
    assert capsys.readouterr().err.strip() == (f"note: the output as an argument ({tmp_path / 'old'}) is now "
                                               f"-o {tmp_path / 'old'} (the old spelling still works)")
    assert got == [tmp_path / "new", tmp_path / "old"]
    assert main(["predict", str(ckpt), str(tmp_path), str(tmp_path / "a"), "-o", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: -o {tmp_path / 'b'} and the output as an argument ({tmp_path / 'a'}) are both "
                          "given") and len(err.splitlines()) == 1, err
    base = ["experiment", "routing", str(tmp_path / "s.zarr"), "--train-sequences", "00", "--test-sequences", "05"]
    assert main([*base, "-o", str(tmp_path / "r"), "--degrade-span", "7"]) == 0
    assert main([*base, str(tmp_path / "r"), "--span", "7"]) == 0
    err = capsys.readouterr().err
    assert "note: --span 7 is now --degrade-span 7" in err and "note: the output as an argument" in err
    assert got[2:] == [(tmp_path / "r", 7)] * 2
    assert main([*base, "-o", str(tmp_path / "r")]) == 0 and got[-1] == (tmp_path / "r", 20)   # the default
    assert main([*base, "-o", str(tmp_path / "r"), "--span", "7", "--degrade-span", "8"]) == 2
    assert "are both given" in capsys.readouterr().err


def test_demo_and_synth_take_out_and_quiet_in_both_spellings(monkeypatch, tmp_path, capsys):
    import admbench.demo as demo
    import admbench.synth.kitti as kitti

    got = []
    monkeypatch.setattr(demo, "run_demo", lambda out, settings, log, device: got.append((out, device)) or {})
    assert main(["demo", "-q"]) == 0 and got[-1] == (Path("demo-out"), "auto")        # the default folder
    assert main(["demo", str(tmp_path / "d"), "--device", "cpu"]) == 0 and got[-1] == (tmp_path / "d", "cpu")
    assert "note: the output as an argument" in capsys.readouterr().err
    monkeypatch.setattr(kitti, "generate_kitti", lambda out, progress, **kw: got.append((out, progress.enabled))
                        or {"sequences": {}, "root": out, "frames": 0, "seconds": 0.0, "frames_per_second": 0.0})
    for args, shown in ((["-o", "k"], True), (["-o", "k", "-q"], False), (["-o", "k", "--no-progress"], False),
                        (["k", "--quiet"], False)):
        assert main(["synth", "kitti", *args]) == 0
        assert got[-1] == (Path("k"), shown), args
