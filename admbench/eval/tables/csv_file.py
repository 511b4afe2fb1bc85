"""A table as CSV: numbers stay plain numbers, text cells a spreadsheet would run as a formula are defused,
and a table with multi-run rows gets each column's std and n beside it."""

from __future__ import annotations

import csv
import io

from admbench.eval.tables.rows import SeedCell, Table, is_number

#: A CSV text cell starting with one of these is run as a formula by spreadsheets: it gets a leading quote.
_CSV_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def csv_text(value) -> str:
    """A text cell for CSV, defused when a spreadsheet would read it as a formula (numbers are not text)."""
    text = str(value)
    return "'" + text if text.startswith(_CSV_FORMULA_START) else text


def _csv_number(v) -> str:
    return repr(float(v)) if is_number(v) else ""


class _CsvRows:
    """A csv writer of rows ending in LF that also quotes a cell holding a CR (csv quotes only the characters of
    its line terminator, and a raw CR ends the row for every CSV reader)."""

    def __init__(self, out: io.StringIO):
        self.out, self.row = out, io.StringIO()
        self.writer = csv.writer(self.row, lineterminator="\r\n")

    def writerow(self, cells) -> None:
        self.row.seek(0)
        self.row.truncate()
        self.writer.writerow(cells)
        self.out.write(self.row.getvalue()[:-2] + "\n")


def to_csv(table: Table) -> str:
    """One line per row; a table with multi-run rows gets `<column> std` and `<column> n` beside each column
    (the column itself holds the mean)."""
    buf = io.StringIO()
    writer = _CsvRows(buf)
    multi = any(r.multi_run for r in table.rows)
    heads = [csv_text(h) for h in table.headers]
    if multi:
        heads = [x for h in heads for x in (h, csv_text(f"{h} std"), csv_text(f"{h} n"))]
    writer.writerow(["table", "group", "method", "aligned", "metric", "source", "runs"] + heads if multi else
                    ["table", "group", "method", "aligned", "metric", "source"] + heads)
    for row in table.rows:
        cells = []
        for v in row.values:
            if isinstance(v, SeedCell):
                cells += [_csv_number(v.mean), _csv_number(v.std) if v.n else "", str(v.n)]
                continue
            cell = v if v == "fail" else _csv_number(v)
            cells += [cell, "", ("1" if row.source == "measured" and is_number(v) else "")] if multi else [cell]
        text = [csv_text(x) for x in (table.layout.kind, row.group, row.method)]
        lead = text + [int(row.aligned), csv_text(row.metric), csv_text(row.source_text)]
        writer.writerow(lead + ([row.runs if row.source == "measured" else ""] if multi else []) + cells)
    return buf.getvalue()
