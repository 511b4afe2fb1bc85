"""What every renderer shares: the value a cell compares by, the best cells of a table (bold), a cell's text."""

from __future__ import annotations

import re

from admbench.eval.tables.rows import SeedCell, Table, is_number


def compared_value(v):
    """The number a cell compares by: a `SeedCell`'s mean, a plain number itself, else None."""
    if isinstance(v, SeedCell):
        return v.mean if v.n else None
    return v if is_number(v) else None


def best_cells(table: Table) -> set[tuple[int, int]]:
    """(row, column) cells holding the lowest value of their column within their group (RPE: across the
    configurations of the same data, per metric, since that table compares them); a multi-run cell competes with
    its mean. A column with fewer than two values in a group has no best (nothing was compared)."""
    best = set()
    grouped = table.layout.kind != "rpe"
    for group in dict.fromkeys((r.group if grouped else "", r.data) for r in table.rows):
        idx = [i for i, r in enumerate(table.rows) if (r.group if grouped else "", r.data) == group]
        for metric in dict.fromkeys(table.rows[i].metric for i in idx):
            sub = [i for i in idx if table.rows[i].metric == metric]
            for c in range(len(table.headers)):
                vals = [(compared_value(table.rows[i].values[c]), i) for i in sub]
                vals = [(v, i) for v, i in vals if v is not None]
                if len(vals) >= 2:
                    low = min(v for v, _ in vals)
                    best |= {(i, c) for v, i in vals if v == low}
    return best


def data_note(table: Table) -> str | None:
    """The note a table with rows measured on other data than the caption's carries (None without such rows)."""
    kinds = sorted({r.data for r in table.rows if r.data})
    if not kinds:
        return None
    return (f"Rows marked 'measured, {' / '.join(kinds)}' were measured on {' / '.join(kinds)} data, not on the data "
            "the caption names; they form their own groups and are compared (bold) only with each other.")


def cell_text(v, decimals: int, pm: str = "±") -> str:
    """A cell as text: ``fail`` kept, a multi-run cell ``mean ± std (n)``, no value ``--``."""
    if v == "fail":
        return "fail"
    if isinstance(v, SeedCell):
        if not v.n:
            return "--"
        return f"{v.mean:.{decimals}f} {pm} {v.std:.{decimals}f} ({v.n})"
    if not is_number(v):
        return "--"
    return f"{v:.{decimals}f}"


#: Line breaks (CommonMark and TeX end a line at CR too), Unicode line separators and other control characters:
#: in a table cell each becomes a space (a raw one would end the row, or stop LaTeX).
LINE_BREAKING = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029]")
