"""`admbench runs [DIR]`: the training runs under a folder, one line each; `admbench runs compare A B`."""

from __future__ import annotations

from pathlib import Path

import typer
from typer.core import TyperGroup


class _ListByDefault(TyperGroup):
    """`admbench runs` and `admbench runs DIR` list; a sub-command name (`compare`, `list`) runs that one."""

    def parse_args(self, ctx, args):
        if not args or (args[0] not in self.commands and not args[0].startswith("-")):
            args = ["list", *args]
        return super().parse_args(ctx, args)


runs_app = typer.Typer(cls=_ListByDefault, help="List the training runs under a folder (default runs/), or "
                       "compare two: `admbench runs [DIR]`, `admbench runs compare A B`.")


@runs_app.command("list")
def list_command(
    folder: Path = typer.Argument(Path("runs"), help="Folder holding run folders and seed sets (searched below)."),
) -> None:
    """One line per run folder: config name, sensors, epochs done/planned, best metric and epoch, device, wall time."""
    from admbench.train.run_listing import find_runs, listing_lines

    entries = find_runs(folder)
    if not entries:
        typer.echo(f"no run folders under {folder} (a run folder has an admbench_output.json of kind 'run')")
        return
    for line in listing_lines(entries):
        typer.echo(line)


@runs_app.command("compare")
def compare_command(
    a: Path = typer.Argument(..., help="A run folder."),
    b: Path = typer.Argument(..., help="Another run folder."),
) -> None:
    """The config keys whose values differ, and both runs' epochs, best checkpoint and last metrics side by side."""
    from admbench.train.run_listing import compare_runs, comparison_lines

    for line in comparison_lines(compare_runs(a, b)):
        typer.echo(line)


def register(app: typer.Typer) -> None:
    app.add_typer(runs_app, name="runs")
