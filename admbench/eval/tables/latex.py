"""A table as LaTeX (booktabs): bold best values, each special character of a text cell escaped once."""

from __future__ import annotations

from admbench.eval.tables.cells import LINE_BREAKING, best_cells, cell_text, data_note
from admbench.eval.tables.rows import Table

_TEX_SPECIALS = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
                 "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
                 "|": r"\textbar{}", "<": r"\textless{}", ">": r"\textgreater{}", "–": "--", "±": r"$\pm$"}


def tex_escape(text: str) -> str:
    """``text`` as literal LaTeX (each special character replaced once, so the escapes never stack)."""
    return "".join(_TEX_SPECIALS.get(ch, ch) for ch in LINE_BREAKING.sub(" ", str(text)))


_tex = tex_escape


def to_latex(table: Table) -> str:
    lay, best = table.layout, best_cells(table)
    ncols = 2 + len(table.headers)
    out = [r"\begin{table}[tp]", r"\centering", r"\scriptsize", rf"\caption{{{_tex(lay.title)}}}",
           r"\begin{tabular}{ll" + "c" * len(table.headers) + "}", r"\toprule"]
    if lay.paired:
        n = len(lay.pair_tex)   # the quantities of each column, side by side under its name
        out.append(r"\textbf{Method} & \textbf{Source} & " + " & ".join(
            rf"\multicolumn{{{n}}}{{c}}{{\textbf{{{_tex('Avg.' if c == 'avg' else c)}}}}}"
            for c in lay.columns) + r" \\")
        out.append("".join(rf"\cmidrule(lr){{{3 + n * k}-{2 + n * (k + 1)}}}" for k in range(len(lay.columns))))
        out.append("& & " + " & ".join([" & ".join(lay.pair_tex)] * len(lay.columns)) + r" \\")
    else:
        heads = [_tex(h) for h in table.headers]
        out.append(r"\textbf{Method} & \textbf{Source} & " + " & ".join(rf"\textbf{{{h}}}" for h in heads) + r" \\")
    out.append(r"\midrule")
    group = None
    for i, row in enumerate(table.rows):
        if row.group != group:
            if group is not None:
                out.append(r"\midrule")
            group = row.group
            out += [rf"\multicolumn{{{ncols}}}{{c}}{{\textbf{{{_tex(group)}}}}} \\", r"\midrule"]
        cells = []
        for c, v in enumerate(row.values):
            text = cell_text(v, lay.decimals(c), pm=r"$\pm$")
            text = r"\textit{fail}" if v == "fail" else text
            cells.append(rf"\textbf{{{text}}}" if (i, c) in best else text)
        label = _tex(row.method) + ("*" if row.aligned else "")
        if row.metric:
            label += " " + _tex(row.metric)
        out.append(" & ".join([label, _tex(row.source_text)] + cells) + r" \\")
    out += [r"\bottomrule", r"\end{tabular}"]
    notes = [table.note] if table.note else []
    if any(r.multi_run for r in table.rows):
        notes.append("mean ± std (n) = mean, sample standard deviation and number of runs (seeds); bold by the mean.")
    if data_note(table):
        notes.append(data_note(table))
    if notes:
        out.append(rf"\par\smallskip{{\footnotesize {_tex(' '.join(notes))}}}")
    out += [rf"\label{{tab:{lay.kind}}}", r"\end{table}"]
    return "\n".join(out) + "\n"
