"""Results-spec rows over several runs (a prediction seed set, or a list of prediction folders): `mean ± std (n)`
cells, bold by the mean, CSV mean/std/n columns; text cells escaped for Markdown and LaTeX, CSV formulas defused."""

from __future__ import annotations

import csv
import io
import re

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.eval import tables as tb
from admbench.eval import write_kitti
from admbench.eval.kitti_drift import kitti_drift
from admbench.geometry.se3 import euler_to_matrix, make_pose
from admbench.predict import folder as pf
from admbench.seed_sets import write_seed_set

SEQS = {"05": 500, "07": 300, "10": 400}


def _drive(n: int, scale: float = 1.0) -> np.ndarray:
    """A 1 m/frame curve; ``scale`` != 1 stretches it (a translation drift of about |scale - 1|)."""
    yaw = np.cumsum(np.full(n, 0.004))
    rot = euler_to_matrix(np.stack([np.zeros(n), yaw, np.zeros(n)], 1))
    pos = scale * np.cumsum(np.stack([np.sin(yaw), np.zeros(n), np.cos(yaw)], 1), axis=0)
    return make_pose(rot, pos)


def _prediction(out, scale: float):
    request = {"checkpoint": {"path": f"ckpt-{scale}"}, "sequences": list(SEQS),
               "identity": {"checkpoint_sha256": str(scale)}}
    pf.prepare(out, request)
    for seq, n in SEQS.items():
        write_kitti(out / "trajectories" / f"{seq}.txt", _drive(n, scale))
        write_kitti(out / "ground_truth" / f"{seq}.txt", _drive(n))
    pf.write_record(out, {"sequences": list(SEQS), "poses": dict(SEQS), "sha256": pf.content_digests(out, list(SEQS))})
    return out


def _t_rel(scale: float, seq: str) -> float:
    return kitti_drift(_drive(SEQS[seq]), _drive(SEQS[seq], scale)).t_rel_percent


A = (1.010, 1.020, 1.030)          # mean drift ~2 %
B = (1.004, 1.045, 1.050)          # lowest single seed, higher mean


@pytest.fixture
def spec(tmp_path):
    for k, s in enumerate(A):
        _prediction(tmp_path / "a" / f"run{k}", s)
    root = tmp_path / "b"
    pf.prepare(root, {"identity": {"seeds": [0, 1, 2]}, "seeds": [0, 1, 2]}, kind=pf.SET_KIND)
    for k, s in enumerate(B):
        _prediction(root / f"seed-{k}", s)
    write_seed_set(root, [0, 1, 2], complete=[0, 1, 2])
    _prediction(tmp_path / "single", 1.003)
    path = tmp_path / "spec.yaml"
    path.write_text("spec_version: 1\ngt: single/ground_truth\nrows:\n"
                    "  - {table: kitti_drift, method: A, config: LIO, predictions: [a/run0, a/run1, a/run2]}\n"
                    "  - {table: kitti_drift, method: B, config: LIO, predictions: b}\n"
                    "  - {table: kitti_drift, method: C, config: VIO, predictions: single}\n")
    return path


def _cell(vals, decimals=2, pm="±") -> str:
    return f"{np.mean(vals):.{decimals}f} {pm} {np.std(vals, ddof=1):.{decimals}f} ({len(vals)})"


def test_multi_run_rows_render_mean_std_n(spec, tmp_path):
    out = tmp_path / "t"
    assert main(["eval", "--table", str(spec), "--out", str(out), "--no-reported"]) == 0
    md = (out / "kitti_drift.md").read_text()
    a05, b05 = [_t_rel(s, "05") for s in A], [_t_rel(s, "05") for s in B]
    assert min(b05) < min(a05) and np.mean(b05) > np.mean(a05)
    row_a = next(line for line in md.splitlines() if line.startswith("| A |"))
    row_b = next(line for line in md.splitlines() if line.startswith("| B |"))
    row_c = next(line for line in md.splitlines() if line.startswith("| C |"))
    assert f"| **{_cell(a05)}** |" in row_a          # bold by the mean, though B has the lowest single seed
    assert f"| {_cell(b05)} |" in row_b and "**" not in row_b.split("|")[3]
    assert "±" not in row_c and f"{_t_rel(1.003, '05'):.2f}" in row_c
    assert "mean ± std (n)" in md
    tex = (out / "kitti_drift.tex").read_text()
    pm = r"$\pm$"
    assert r"\textbf{" + _cell(a05, pm=pm) + "}" in tex and _cell(b05, pm=pm) in tex
    rows = list(csv.DictReader((out / "kitti_drift.csv").open()))
    a, b, c = (next(r for r in rows if r["method"] == m) for m in "ABC")
    assert float(a["05 t_rel (%)"]) == pytest.approx(np.mean(a05), rel=1e-9)
    assert float(a["05 t_rel (%) std"]) == pytest.approx(np.std(a05, ddof=1), rel=1e-9)
    assert a["05 t_rel (%) n"] == "3" and a["runs"] == "3" and b["runs"] == "3"
    assert float(b["05 t_rel (%)"]) == pytest.approx(np.mean(b05), rel=1e-9)
    assert c["05 t_rel (%) std"] == "" and c["05 t_rel (%) n"] == "1" and c["runs"] == "1"
    # the derived 'overall' cell of a run is that run's mean over its columns; the row aggregates those
    overall = [np.mean([_t_rel(s, q) for q in SEQS]) for s in A]
    assert float(a["overall t_rel (%)"]) == pytest.approx(np.mean(overall), rel=1e-9)


def test_a_single_run_table_keeps_its_columns(spec, tmp_path):
    spec.write_text("spec_version: 1\ngt: single/ground_truth\nrows:\n"
                    "  - {table: kitti_drift, method: C, config: VIO, predictions: single}\n")
    assert main(["eval", "--table", str(spec), "--out", str(tmp_path / "t"), "--format", "csv"]) == 0
    header = (tmp_path / "t" / "kitti_drift.csv").read_text().splitlines()[0].split(",")
    assert header[:6] == ["table", "group", "method", "aligned", "metric", "source"]
    assert not any(h.endswith((" std", " n")) for h in header) and "runs" not in header


def test_an_incomplete_prediction_folder_in_a_spec_is_refused(spec, tmp_path, capsys):
    (tmp_path / "a" / "run1" / pf.RECORD).unlink()
    assert main(["eval", "--table", str(spec)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "run1: incomplete prediction folder" in err


def test_predictions_must_be_a_folder_or_a_list_of_folders(spec, capsys):
    spec.write_text("spec_version: 1\ngt: g\nrows:\n"
                    "  - {table: kitti_drift, method: A, config: LIO, predictions: []}\n")
    assert main(["eval", "--table", str(spec)]) == 2
    assert "predictions must be a folder" in capsys.readouterr().err


NASTY = r"A|B $x$ ~y^2 & 50% #1 _z {w} \q *s* [l](u) <b>"


def _table(method: str = NASTY, group: str = "G|1 & _g_", values=(1.5, 3.5, 2.5)) -> tb.Table:
    layout = tb.LAYOUTS["lio_ate"]
    return tb.Table(layout, [tb.Row(group, method, "measured", list(values)),
                             tb.Row(group, "plain", "reported", [2.0, 4.0, 3.0], aligned=True)])


def test_markdown_cells_show_their_text_literally():
    from markdown_it import MarkdownIt

    md = tb.to_markdown(_table())
    html = MarkdownIt("commonmark").enable("table").render(md)
    cells = re.findall(r"<td[^>]*>(.*?)</td>", html)
    import html as htmllib

    texts = [htmllib.unescape(c) for c in cells]
    assert NASTY in texts and "G|1 & _g_" in [re.sub("</?strong>", "", t) for t in texts]
    rows = re.findall(r"<tr>(.*?)</tr>", html, flags=re.S)
    assert all(len(re.findall(r"<t[dh]", r)) == 2 + 3 for r in rows)      # no '|' split a cell
    assert "plain*" in texts                                                 # the aligned mark stays a star
    assert "<b>" not in html.replace("&lt;b&gt;", "")


def _tex_unescape(text: str) -> str:
    """Undo `tex_escape` (and check nothing special is left raw)."""
    table = {r"\textbackslash{}": "\\", r"\textasciitilde{}": "~", r"\textasciicircum{}": "^", r"\textbar{}": "|",
             r"\textless{}": "<", r"\textgreater{}": ">", r"\&": "&", r"\%": "%", r"\$": "$", r"\#": "#",
             r"\_": "_", r"\{": "{", r"\}": "}"}
    out, i = "", 0
    while i < len(text):
        for k, v in table.items():
            if text.startswith(k, i):
                out, i = out + v, i + len(k)
                break
        else:
            assert text[i] not in "\\&%$#_{}~^", (text, i)
            out, i = out + text[i], i + 1
    return out


def test_latex_cells_escape_every_special():
    tex = tb.to_latex(_table())
    line = next(line for line in tex.splitlines() if "measured" in line)
    label = line.split(" & ")[0]
    assert _tex_unescape(label) == NASTY
    assert line.count(" & ") == 1 + 3                                         # no '&' split a cell
    group = next(line for line in tex.splitlines() if "multicolumn" in line and "G" in line)
    assert r"G\textbar{}1 \& \_g\_" in group
    assert tb.tex_escape("a–b ± c") == r"a--b $\pm$ c"


def test_csv_defuses_formulas_and_keeps_numbers_numeric():
    table = _table(method="=HYPERLINK(\"http://x\")", group="-5 dB", values=(-0.5, -3.25, 1e-9))
    table.rows.append(tb.Row("+g", "@SUM(A1)", "measured", [0.1, -0.2, 0.3]))
    rows = list(csv.reader(io.StringIO(tb.to_csv(table))))
    body = {r[2]: r for r in rows[1:]}
    assert "'=HYPERLINK(\"http://x\")" in body and "'@SUM(A1)" in body
    first = body["'=HYPERLINK(\"http://x\")"]
    assert first[1] == "'-5 dB" and first[6:] == ["-0.5", "-3.25", "1e-09"]
    assert body["'@SUM(A1)"][1] == "'+g" and body["'@SUM(A1)"][7] == "-0.2"
    assert [float(v) for v in first[6:]] == [-0.5, -3.25, 1e-9]


def test_group_and_method_of_a_spec_are_escaped_end_to_end(tmp_path):
    _prediction(tmp_path / "p", 1.01)
    (tmp_path / "spec.yaml").write_text(
        "spec_version: 1\ngt: p/ground_truth\nrows:\n"
        "  - table: ablation\n    method: 'NN | 50% _x_'\n    group: 'R&D #2'\n    predictions: p\n"
        "    sequences: {static: '05', dynamic: '07'}\n")
    assert main(["eval", "--table", str(tmp_path / "spec.yaml"), "--out", str(tmp_path / "t"), "--no-reported"]) == 0
    md = (tmp_path / "t" / "ablation.md").read_text()
    assert r"| NN \| 50% \_x\_ | measured |" in md and r"**R\&D \#2**" in md
    tex = (tmp_path / "t" / "ablation.tex").read_text()
    assert r"NN \textbar{} 50\% \_x\_ & measured" in tex and r"\textbf{R\&D \#2}" in tex


@pytest.mark.parametrize("breaking", ["\r", "\r\n", "\n", "\u2028", "\u2029", "\x85", "\x0b", "\x0c", "\x00", "\x1b",
                                      "\x7f", "\t"])
def test_line_breaks_and_control_characters_in_text_cells_become_spaces(breaking):
    """CommonMark ends a line at CR as at LF; LaTeX stops at control characters and U+2028: a cell holds none."""
    table = _table(method=f"a{breaking}b|c", group=f"G{breaking}1")
    md, tex = tb.to_markdown(table), tb.to_latex(table)
    for text in (md, tex):
        assert not re.search("[\x00-\x08\x0b-\x1f\x7f-\x9f\u2028\u2029]", text)
    md_rows = [line for line in re.split(r"\r\n|\r|\n", md) if line.startswith("|")]
    assert len({len(re.findall(r"(?<!\\)\|", line)) for line in md_rows}) == 1
    sp = " " * len(breaking)
    assert rf"| a{sp}b\|c | measured |" in md and f"| **G{sp}1** |" in md
    assert rf"a{sp}b\textbar{{}}c & measured" in tex and rf"\textbf{{G{sp}1}}" in tex


def test_csv_text_with_carriage_returns_stays_in_its_cell():
    table = _table(method="\rx\r\ny,\"q\"", group="g\r1")
    text = tb.to_csv(table)
    rows = list(csv.reader(io.StringIO(text, newline="")))
    assert len(rows) == 3 and {len(r) for r in rows} == {len(rows[0])}
    assert rows[1][1:3] == ["g\r1", "'\rx\r\ny,\"q\""]
    assert text.count("\n") == 4 and "\r\n" not in text.replace("\rx\r\ny", "")   # rows end in LF as before
