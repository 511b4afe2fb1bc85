"""Entry point of the `admbench` console script.

Each pipeline stage lives in its own module `admbench.cli.<stage>` exposing ``register(app)``;
the stages are listed here in pipeline order, so `admbench --help` reads like the pipeline.
Heavy libraries (torch, open3d) are imported inside the commands, so `--help` stays fast.

A command line that starts with a stage's name (`admbench eval ...`) registers that stage only: building
every command's parser (~30 ms) and importing every stage's module is time a short `eval` has no use for.
Anything else (root options, `--help`, a typo, shell completion) and the module's `app` get every stage,
in pipeline order.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import re
import sys

import typer

from admbench import __version__
from admbench.cli import examples
from admbench.cli.help_format import flags_take_no_value
from admbench.errors import AdmbenchError

STAGES = ["synth", "check", "preprocess", "inspect", "train", "runs", "predict", "baseline", "benchmark", "eval",
          "experiment", "view", "demo"]

_app = typer.Typer(
    name="admbench",
    help="Learned multi-sensor ego-motion estimation: raw KITTI / CARLA-Loc -> Zarr -> ADM-Fusion -> paper tables.",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"admbench {__version__}")
        raise typer.Exit()


@_app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    """admbench: preprocess, train, predict and evaluate multi-sensor odometry."""


#: Stages registered so far, and the stage of each command or group `_app` holds (for the order).
_registered: list[str] = []
_stage_of: dict[int, int] = {}


def _register(stages: list[str]) -> typer.Typer:
    """``_app`` with ``stages`` registered (each once), commands and groups in pipeline order."""
    for stage in stages:
        if stage in _registered or importlib.util.find_spec(f"admbench.cli.{stage}") is None:
            continue
        before = {id(info) for info in _app.registered_commands + _app.registered_groups}
        importlib.import_module(f"admbench.cli.{stage}").register(_app)
        _registered.append(stage)
        for info in _app.registered_commands + _app.registered_groups:
            if id(info) not in before:
                _stage_of[id(info)] = STAGES.index(stage)
    _app.registered_commands.sort(key=lambda info: _stage_of.get(id(info), len(STAGES)))
    _app.registered_groups.sort(key=lambda info: _stage_of.get(id(info), len(STAGES)))
    examples.apply(_app)   # each command's --help ends with its examples (admbench/cli/examples.py)
    flags_take_no_value()  # a flag's help row shows no `<bool>` (admbench/cli/help_format.py)
    return _app


def __getattr__(name: str):
    """`admbench.cli.main.app`: the app with every stage (for tests and tools that walk the commands)."""
    if name == "app":
        return _register(STAGES)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _app_for(argv: list[str] | None) -> typer.Typer:
    """The app for one command line: only the named stage's commands when it starts with a stage."""
    args = sys.argv[1:] if argv is None else argv
    if args and args[0] in STAGES and "_ADMBENCH_COMPLETE" not in os.environ:   # not shell completion
        return _register([args[0]])
    return _register(STAGES)


INTERRUPTED = "interrupted; rerun the same command to resume"


def _interrupted(exc: BaseException) -> bool:
    """True for the exit typer turns Ctrl-C into (an Exit(130) raised *from* the KeyboardInterrupt).

    A command that reports its own interruption (synth's progress bar) raises Exit(130) while handling
    the KeyboardInterrupt, not from it, and is not reported a second time.
    """
    seen = 0
    while exc is not None and seen < 8:
        if isinstance(exc.__cause__, KeyboardInterrupt):
            return True
        exc, seen = exc.__context__, seen + 1
    return False


def _os_error_line(exc: OSError) -> str | None:
    """One line for an OSError about a path the user gave (no permission, name too long, ...), else None."""
    from admbench.disk_full import is_disk_full

    if is_disk_full(exc):
        return f"error: {exc.filename or 'output'}: no space left on the device ({exc.strerror})"
    if exc.filename is None or exc.strerror is None:
        return None
    where = f"{exc.filename} -> {exc.filename2}" if exc.filename2 is not None else f"{exc.filename}"
    return f"error: {where}: {exc.strerror}"


#: What ends a line for a terminal or a log reader (Python's str.splitlines): shown escaped inside a message.
_LINE_BREAKS = re.compile("[\n\r\x0b\x0c\x1c-\x1e\x85\u2028\u2029]")


def _one_line(text: str) -> str:
    """An error message on one line: a line break inside it (a path or a value holding one) is shown escaped."""
    return _LINE_BREAKS.sub(lambda m: repr(m.group())[1:-1], text)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; user errors print one line to stderr and exit 2 (no traceback), Ctrl-C exits 130."""
    try:
        _app_for(argv)(args=argv, prog_name="admbench")
    except AdmbenchError as exc:
        typer.echo(_one_line(f"error: {exc}"), err=True)
        return 2
    except OSError as exc:
        line = _os_error_line(exc)
        if line is None:
            raise
        typer.echo(_one_line(line), err=True)
        return 2
    except KeyboardInterrupt:
        typer.echo(INTERRUPTED, err=True)
        return 130
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        if code == 130 and _interrupted(exc):
            typer.echo(INTERRUPTED, err=True)
        return code
    return 0


if __name__ == "__main__":
    sys.exit(main())
