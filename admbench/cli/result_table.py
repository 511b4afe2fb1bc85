"""Result tables on the terminal that never cut a number or a header.

A table wider than the terminal (80 columns in a pipe or a CI log) is printed as one block per row
instead (each a list of `header: value`), so every digit stays readable; below `MIN_BLOCK_WIDTH` columns
as plain lines; the full table is always in `--json` / `--csv`.
"""

from __future__ import annotations

from collections.abc import Sequence

#: Narrowest terminal a block (`header  value`, the longest header is ~25 characters) is drawn in.
MIN_BLOCK_WIDTH = 40


def _wide(title: str, headers: Sequence[str], rows: Sequence[Sequence[str]]):
    from rich.table import Table

    table = Table(title=title)
    for i, head in enumerate(headers):
        table.add_column(head, justify="left" if i == 0 else "right", no_wrap=True)
    for row in rows:
        table.add_row(*row)
    return table


def _fits(console, table) -> bool:
    from rich.measure import Measurement

    unbounded = console.options.update_width(1_000_000)    # a measure is clamped to the width it is given
    return Measurement.get(console, unbounded, table).maximum <= console.width


def print_table(console, title: str, headers: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
    """Print ``rows`` (first cell: the row's name) under ``headers``, as one table if it fits the console's
    width, else one block per row (`headers[0] name`, then each non-empty `header  value`)."""
    from rich.table import Table

    table = _wide(title, headers, rows)
    if _fits(console, table):
        console.print(table)
        return
    if console.width < MIN_BLOCK_WIDTH:   # too narrow even for blocks: plain `header: value` lines, never cut
        for row in rows:
            print(f"{title}, {headers[0]} {row[0]}:")
            for head, cell in zip(headers[1:], row[1:]):
                if cell != "":
                    print(f"  {head}: {cell}")
        return
    if len(rows) > 1:
        console.print(f"{title}: one block per {headers[0]} (the table is wider than the terminal; in full: --json)")
    for row in rows:
        block = Table(title=f"{headers[0]} {row[0]}", show_header=False, title_justify="left")
        block.add_column(overflow="fold")
        block.add_column(justify="right", overflow="fold")
        for head, cell in zip(headers[1:], row[1:]):
            if cell != "":
                block.add_row(head, cell)
        console.print(block)
