"""A table as Markdown: bold best values, text cells escaped so that a `|` never splits a cell."""

from __future__ import annotations

from admbench.eval.tables.cells import LINE_BREAKING, best_cells, cell_text, data_note
from admbench.eval.tables.rows import Row, Table

#: Markdown characters that a table cell shows literally only when backslash-escaped (CommonMark lets any
#: ASCII punctuation be escaped, so the escape never shows).
_MD_SPECIALS = set("\\`*_{}[]<>#|$~^&")


def md_escape(text: str) -> str:
    """``text`` as literal Markdown (a `|` no longer splits the cell, `_`/`*`/`$`/`~` start nothing)."""
    return "".join("\\" + ch if ch in _MD_SPECIALS else ch for ch in LINE_BREAKING.sub(" ", str(text)))


def _md_label(row: Row) -> str:
    return md_escape(row.method) + ("\\*" if row.aligned else "") + (f" {md_escape(row.metric)}" if row.metric else "")


def to_markdown(table: Table) -> str:
    lay, best = table.layout, best_cells(table)
    head = ["Method", "Source"] + table.headers
    lines = [f"**{md_escape(lay.title)}**", "", "| " + " | ".join(md_escape(h) for h in head) + " |",
             "|" + "---|" * len(head)]
    group = None
    for i, row in enumerate(table.rows):
        if row.group != group:
            group = row.group
            lines.append(f"| **{md_escape(group)}** |" + " |" * (len(head) - 1))
        cells = []
        for c, v in enumerate(row.values):
            text = cell_text(v, lay.decimals(c))
            cells.append(f"**{text}**" if (i, c) in best else (f"*{text}*" if v == "fail" else text))
        lines.append("| " + " | ".join([_md_label(row), md_escape(row.source_text)] + cells) + " |")
    if any(r.multi_run for r in table.rows):
        lines += ["", md_escape("mean ± std (n) = mean, sample standard deviation and number of runs (seeds); "
                                "bold by the mean.")]
    lines += ["", f"_{md_escape(table.note)}_"] if table.note else []
    lines += ["", md_escape(data_note(table))] if data_note(table) else []
    return "\n".join(lines) + "\n"
