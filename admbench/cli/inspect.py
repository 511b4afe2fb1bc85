"""`admbench inspect STORE [--check]`: what a store holds, and whether it is sound."""

from __future__ import annotations

from pathlib import Path

import typer


def inspect(
    store: Path = typer.Argument(..., help="Zarr store written by admbench preprocess."),
    check: bool = typer.Option(False, "--check", help="Verify everything; exit 1 listing each problem."),
) -> None:
    """Show a store's sequences, arrays, statistics and provenance; --check verifies it."""
    from admbench.store import check_store
    from admbench.store.describe import describe_store

    typer.echo(describe_store(store))
    if check:
        problems = check_store(store)
        if problems:
            for p in problems:
                typer.echo(f"problem: {p}", err=True)
            typer.echo(f"check failed: {len(problems)} problem(s)", err=True)
            raise typer.Exit(1)
        typer.echo("check passed")


def register(app: typer.Typer) -> None:
    app.command("inspect")(inspect)
