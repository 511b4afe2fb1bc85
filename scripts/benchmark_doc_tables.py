"""docs/benchmark.md's published tables, rendered from a committed benchmark record (its robustness.json):

    .venv/bin/python scripts/benchmark_doc_tables.py docs/records/robustness_long_05.json

Conditions are rows and methods columns (the command's own robustness.md has methods as rows); each value is the
mean ± sample std with its n (training seeds × condition seeds), then each method's mRR / mCE with the count of
conditions they cover. tests/benchmark/test_published_tables.py checks that the docs hold exactly this output.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

BEGIN, END = "<!-- tables from {record}: begin -->", "<!-- tables from {record}: end -->"
METRICS = {"t_rel": "t_rel (%)", "ate": "ATE* (m)"}


def value(report: dict[str, Any], method: str, cell: str, metric: str) -> str:
    condition = cell.split("/")[0]
    why = report["status"][method].get(condition)
    if why:
        return why
    agg = (report["cells"][method].get(cell) or {}).get(metric)
    if not agg or agg["mean"] is None:
        return "–"
    if (agg.get("n") or 0) > 1 and agg.get("std") is not None:
        return f"{agg['mean']:.2f} ± {agg['std']:.2f} ({agg['n']})"
    return f"{agg['mean']:.2f}"


def summary_line(report: dict[str, Any], metric: str) -> str:
    parts = []
    for m in report["methods"]:
        s = report["summary"][metric][m]
        if s.get("mRR") is None and s.get("mRR_n") in (0, None):
            continue
        mrr = "–" if s["mRR"] is None else f"{s['mRR']:.2f}"
        mce = "–" if s["mCE"] is None else f"{s['mCE']:.2f}"
        parts.append(f"{report['labels'][m]} mRR {mrr}, mCE {mce} ({s['mRR_n']}/{s['conditions']})")
    return f"{METRICS[metric]}: " + "; ".join(parts) + "."


def tables(report: dict[str, Any]) -> str:
    methods = report["methods"]
    def levels(c: str) -> list[str]:   # a scene (another world) has one level, "-", like clean
        return ["-"] if any(f"{c}/-" in report["cells"].get(m, {}) for m in methods) else report["severities"]

    cells = ["clean/-"] + [f"{c}/{s}" for c in report["conditions"] if c != "clean" for s in levels(c)]
    lines: list[str] = []
    for metric, title in METRICS.items():
        lines.append("| condition | " + " | ".join(f"{report['labels'][m]} {title}" for m in methods) + " |")
        lines.append("|---|" + "---|" * len(methods))
        for cell in cells:
            name = cell.split("/")[0] if len(report["severities"]) == 1 or cell.endswith("/-") else cell
            lines.append(f"| {name} | " + " | ".join(value(report, m, cell, metric) for m in methods) + " |")
        lines.append("")
        lines.append(summary_line(report, metric))
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def block(record: str, report: dict[str, Any]) -> str:
    """The text docs/benchmark.md holds between its markers for ``record``."""
    return BEGIN.format(record=record) + "\n\n" + tables(report) + "\n" + END.format(record=record)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("record", type=Path)
    args = p.parse_args(argv)
    print(block(args.record.as_posix(), json.loads(args.record.read_text())))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
