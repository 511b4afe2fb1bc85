"""Entry point of the `admbench` console script.

Each pipeline stage lives in its own module `admbench.cli.<stage>` exposing ``register(app)``;
the stages are listed here in pipeline order, so `admbench --help` reads like the pipeline.
Heavy libraries (torch, open3d) are imported inside the commands, so `--help` stays fast.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys

import typer

from admbench import __version__
from admbench.errors import AdmbenchError

STAGES = ["synth", "preprocess", "inspect", "train", "predict", "baseline", "eval", "experiment", "demo"]

app = typer.Typer(
    name="admbench",
    help="Learned multi-sensor ego-motion estimation: raw KITTI / CARLA-Loc -> Zarr -> ADM-Fusion -> paper tables.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"admbench {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version and exit."),
) -> None:
    """admbench: preprocess, train, predict and evaluate multi-sensor odometry."""


for _stage in STAGES:
    if importlib.util.find_spec(f"admbench.cli.{_stage}") is not None:
        importlib.import_module(f"admbench.cli.{_stage}").register(app)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; user errors print one line to stderr and exit 2 (no traceback)."""
    try:
        app(args=argv, prog_name="admbench")
    except AdmbenchError as exc:
        typer.echo(f"error: {exc}", err=True)
        return 2
    except OSError as exc:
        from admbench.disk_full import is_disk_full

        if not is_disk_full(exc):
            raise
        typer.echo(f"error: {exc.filename or 'output'}: no space left on the device ({exc.strerror})", err=True)
        return 2
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
