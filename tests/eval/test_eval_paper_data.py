"""The shipped paper numbers equal the numbers in the paper's LaTeX tables, row by row."""

import re
from pathlib import Path

import pytest

from admbench.eval.tables import reported_numbers

# The paper's five results tables, copied verbatim from adm_fusion.tex.
PAPER = Path(__file__).resolve().parents[1] / "data" / "paper" / "adm_fusion_tables.tex"
LABELS = {"kitti_drift": "tab:kitti_grouped", "lio_ate": "tab:lio_imu_ate", "carla_ate": "tab:carla_map05_ate",
          "rpe": "tab:rpe_town05_vlio_rvlio", "ablation": "tab:ablation_carla"}


def _latex_rows(label: str) -> list[list]:
    """Data rows (numbers, 'fail', None for '--') of the table with ``label``; comments dropped."""
    text = PAPER.read_text(encoding="utf-8")
    tables = re.findall(r"\\begin\{table\}.*?\\end\{table\}", text, flags=re.S)
    body = next(t for t in tables if f"\\label{{{label}}}" in t)
    body = "\n".join(line.split("%")[0] if not line.lstrip().startswith("%") else "" for line in
                     body.replace(r"\%", "PCT").splitlines())
    body = body.split(r"\midrule", 1)[1].split(r"\bottomrule")[0]
    rows = []
    for raw in body.split(r"\\"):
        cells = [c.strip() for c in raw.split("&")]
        if len(cells) < 3:
            continue
        vals = []
        for c in cells[1:]:
            c = re.sub(r"\\text(bf|it)\{([^}]*)\}", r"\2", c).strip()
            if c == "fail" or c == "--":
                vals.append("fail" if c == "fail" else None)
            elif re.fullmatch(r"[0-9.]+", c):
                vals.append(float(c))
        rows.append(vals)
    return rows


@pytest.mark.parametrize("kind", list(LABELS))
def test_reported_numbers_equal_the_latex(kind):
    data = reported_numbers()[kind]
    shipped = []
    for row in data["rows"]:
        cells = []
        for col in data["columns"]:
            v = row["values"][col]
            cells.extend(v if isinstance(v, list) else [v])
        shipped.append(cells)
    assert shipped == _latex_rows(LABELS[kind])
