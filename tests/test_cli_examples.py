"""Every command's `--help` ends with real examples (parsed by the command's own parser), and the shell
completion options are there."""

from __future__ import annotations

import shlex

import pytest
import typer.main
from typer.testing import CliRunner

from admbench.cli.main import app, main


def _commands(cmd, path=()):
    yield path, cmd
    for name, sub in getattr(cmd, "commands", {}).items():
        yield from _commands(sub, (*path, name))


def _resolve(root, tokens: list[str]):
    """(command path, leaf command, its arguments) of `admbench TOKENS` (a group's default sub-command too)."""
    cmd, path = root, ()
    while hasattr(cmd, "commands"):
        if tokens and tokens[0] in cmd.commands:
            name, tokens = tokens[0], tokens[1:]
        elif "list" in cmd.commands and (not tokens or not tokens[0].startswith("-")):
            name = "list"                                # `admbench runs DIR` lists
        else:
            raise ValueError(f"no sub-command {tokens[:1]} of admbench {' '.join(path)}".rstrip())
        cmd, path = cmd.commands[name], (*path, name)
    return path, cmd, tokens


def example_problem(root, line: str) -> str | None:
    """Why ``line`` is not a command the CLI accepts, None when its own parser takes it.

    The leaf command's own `make_context` parses the arguments in full (unknown options, missing or extra
    arguments, values of the wrong type or outside a choice), without running the command.
    """
    tokens = shlex.split(line)
    if tokens[:1] != ["admbench"]:
        return "does not start with admbench"
    try:
        path, cmd, args = _resolve(root, tokens[1:])
        cmd.make_context(" ".join(("admbench", *path)), list(args))
    except Exception as exc:  # noqa: BLE001 - every parser error is the example's problem
        return f"{type(exc).__name__}: {exc}"
    return None


ROOT = typer.main.get_command(app)
COMMANDS = [(" ".join(path), cmd) for path, cmd in _commands(ROOT)]


@pytest.mark.parametrize("path, cmd", COMMANDS, ids=[p or "admbench" for p, _ in COMMANDS])
def test_help_shows_real_examples(path, cmd):
    result = CliRunner().invoke(app, [*path.split(), "--help"], prog_name="admbench")
    assert result.exit_code == 0, result.output
    shown = [line.strip() for line in result.output.splitlines() if line.strip().startswith("admbench ")]
    assert len(shown) >= 2, f"admbench {path}: --help shows {len(shown)} example(s)"
    written = [line.replace("\\[", "[") for line in (cmd.epilog or "").splitlines()]
    for line in shown:
        assert line in written, f"admbench {path}: example shown cut or rewrapped at 80 columns: {line!r}"
        problem = example_problem(ROOT, line)
        assert problem is None, f"admbench {path}: {line!r}: {problem}"
        target = _resolve(ROOT, shlex.split(line)[1:])[0]
        assert target[:len(path.split())] == tuple(path.split()), (f"admbench {path}: example of another command: "
                                                                   f"{line!r}")


def test_the_check_catches_a_missing_option_an_extra_argument_and_a_bad_value():
    assert example_problem(ROOT, "admbench eval preds/ --gt poses/") is None
    assert "no such option" in example_problem(ROOT, "admbench eval preds/ --gtx poses/").lower()
    assert "unexpected extra argument" in example_problem(ROOT, "admbench inspect a.zarr b.zarr")
    assert "missing parameter: out" in example_problem(ROOT, "admbench predict runs/kitti kitti.zarr").lower()
    assert "valid integer" in example_problem(ROOT, "admbench view s.zarr --every x")
    assert example_problem(ROOT, "admbench predict r s o --device tpu") is None   # free text stays free
    assert "no sub-command" in example_problem(ROOT, "admbench evaluate preds/")


def test_shell_completion_is_offered(capsys):
    result = CliRunner().invoke(app, ["--help"], prog_name="admbench")
    assert "--install-completion" in result.output and "--show-completion" in result.output
    assert main(["--show-completion", "bash"]) == 0
    assert "_ADMBENCH_COMPLETE" in capsys.readouterr().out
