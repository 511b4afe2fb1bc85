"""The benchmark table as Markdown, LaTeX (booktabs, best bold), CSV and JSON, and a heatmap (PNG).

Rows are methods, columns conditions (× severity). A cell a method's sensors do not see reads "n/a (no …)";
a clean-only row reads "–" under every condition. Values are mean ± std over training seeds.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

from admbench import json_io
from admbench.atomic import write_atomic, write_text_atomic
from admbench.benchmark.summary import CLEAN_KEY
from admbench.degrade import conditions

UNITS = {"t_rel": ("t_rel", "%"), "ate": ("ATE*", "m")}


def columns(names: list[str], severities: list[str]) -> list[tuple[str, str]]:
    cols = [CLEAN_KEY]
    for c in names:
        if c != conditions.CLEAN:
            cols += [(c, s) for s in conditions.severities_of(c, severities)]
    return cols


def column_name(col: tuple[str, str], severities: list[str]) -> str:
    c, s = col
    return c if s == "-" or len(severities) == 1 else f"{c}/{s}"


def cell_text(report: dict[str, Any], method: str, col: tuple[str, str], metric: str, digits: int = 2) -> str:
    why = report["status"][method].get(col[0])
    if why:
        return why
    agg = report["cells"][method].get("/".join(col), {}).get(metric)
    if not agg or agg["mean"] is None:
        return "–"
    text = f"{agg['mean']:.{digits}f}"
    return text + (f" ± {agg['std']:.{digits}f}" if _spread(agg) else "")


def _spread(agg: dict[str, Any]) -> bool:
    """Whether a cell shows its std: over two or more replicates (one replicate has no spread to show)."""
    return agg.get("std") is not None and (agg.get("n") or 0) > 1


def _num(v: float | None, digits: int = 2) -> str:
    return "–" if v is None else f"{v:.{digits}f}"


def _mean_text(s: dict[str, Any], key: str) -> str:
    """mRR / mCE with the count of conditions it is the mean over (those that touch the method's sensors)."""
    n, total = s.get(f"{key}_n"), s.get("conditions")
    if s[key] is None:
        return "n/a" if n == 0 else "–"
    return f"{s[key]:.2f} ({n}/{total})" if n is not None and total is not None else f"{s[key]:.2f}"


def _seed_text(report: dict[str, Any]) -> str:
    seeds = report.get("condition_seeds") or [report["condition_seed"]]
    return ", ".join(map(str, seeds)) + (" (± and n over training seeds × condition seeds; a condition that draws "
                                         "nothing — fog, dark, blur, clock offset — is run at seed 0 only)"
                                         if len(seeds) > 1 else "")


def markdown(report: dict[str, Any]) -> str:
    names, sev = report["conditions"], report["severities"]
    cols = columns(names, sev)
    labels = report["labels"]
    lines = [f"# Robustness benchmark ({', '.join(sev)})", "",
             f"Store `{report['store']}`, sequences {', '.join(report['sequences'])}; condition seed(s) "
             f"{_seed_text(report)}; reference for CE: {labels.get(report['reference'], 'none')}. "
             f"t_rel: KITTI devkit, pooled over sequences (%); ATE*: SE(3)-aligned, pooled RMSE (m). "
             f"Values are mean ± std over training seeds (n in the methods list). mRR: mean of clean ÷ corrupted "
             f"error (1 = unaffected); mCE: mean of error ÷ the reference's; both over the conditions that touch "
             f"the method's sensors (in brackets: how many of all; a condition that touches none is n/a, not a "
             f"free 1). "
             f"Wall time of this run {report['wall_seconds']:.0f} s; all cells' own times (cells kept from an "
             f"earlier run included) {report.get('cell_seconds', 0):.0f} s."
             + "".join(f" Scene {n}: store `{p}`." for n, p in (report.get("scenes") or {}).items()), ""]
    corrupted = [c for c in names if c != conditions.CLEAN]
    for metric, (title, unit) in UNITS.items():
        head = [f"{title} ({unit})"] + [column_name(c, sev) for c in cols] + ["mRR", "mCE"]
        lines += [f"## {title} ({unit})", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for m in report["methods"]:
            s = report["summary"][metric][m]
            row = [labels[m]] + [cell_text(report, m, c, metric, 2 if metric == "t_rel" else 3) for c in cols]
            lines.append("| " + " | ".join(row + [_mean_text(s, "mRR"), _mean_text(s, "mCE")]) + " |")
        lines.append("")
    for metric, (title, _) in UNITS.items():
        for part, name in (("rr", "Resilience RR (clean ÷ corrupted)"), ("ce", "Corruption error CE (÷ reference)")):
            lines += [f"### {name}, {title}", "", "| method | " + " | ".join(corrupted) + " |",
                      "|" + "---|" * (len(corrupted) + 1)]
            for m in report["methods"]:
                vals = report["summary"][metric][m][part]
                lines.append(f"| {labels[m]} | " + " | ".join(_num(vals.get(c)) for c in corrupted) + " |")
            lines.append("")
    lines += router_markdown(report) + wall_markdown(report, cols)
    lines += ["## Methods", ""] + [f"- **{labels[m]}** ({', '.join(report['sensors'][m]) or 'no sensor'}; "
                                   f"replicates: {', '.join(report['replicates'][m])}): {report['notes'][m]}"
                                   for m in report["methods"]]
    lines += ["", "## Conditions", "", "| condition | sensors | on | " + " | ".join(conditions.SEVERITIES) +
              " | unit | what |", "|---|---|---|---|---|---|---|---|"]
    for c in names:
        cond = conditions.get(c)
        levels = [str(cond.levels.get(s, "–")) for s in conditions.SEVERITIES]
        lines.append(f"| {c} | {', '.join(cond.sensors) or '–'} | {cond.acts_on or '–'} | " + " | ".join(levels) +
                     f" | {cond.unit or '–'} | {cond.description} |")
    return "\n".join(lines) + "\n"


def router_markdown(report: dict[str, Any]) -> list[str]:
    """Mean router weight per sensor, per fused model and condition: does the degraded sensor lose weight?"""
    out = []
    for m in report["methods"]:
        cells = report["cells"][m]
        keys = [k for k in cells if cells[k].get("router_weights")]
        if not keys:
            continue
        first = cells[keys[0]]["router_weights"]
        for branch in first:
            sensors = list(first[branch])
            out += [f"## Router weights of {report['labels'][m]}, {branch} branch (mean over steps)", "",
                    "| condition | " + " | ".join(sensors) + " |", "|" + "---|" * (len(sensors) + 1)]
            for k in keys:
                w = cells[k]["router_weights"][branch]
                out.append(f"| {k.removesuffix('/-')} | " + " | ".join(f"{w[s]:.3f}" for s in sensors) + " |")
            out.append("")
    return out


def wall_markdown(report: dict[str, Any], cols: list[tuple[str, str]]) -> list[str]:
    sev = report["severities"]
    out = ["## Wall time per cell (s, summed over replicates)", "",
           "| method | " + " | ".join(column_name(c, sev) for c in cols) + " |", "|" + "---|" * (len(cols) + 1)]
    for m in report["methods"]:
        vals = [report["cells"][m].get("/".join(c), {}).get("seconds") for c in cols]
        out.append(f"| {report['labels'][m]} | " + " | ".join(_num(v, 1) for v in vals) + " |")
    return out + [""]


def _tex(text: str) -> str:
    for a, b in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_"), ("#", r"\#"),
                 ("±", r"$\pm$"), ("×", r"$\times$"), ("÷", r"$\div$")):
        text = text.replace(a, b)
    return text


def latex(report: dict[str, Any]) -> str:
    """t_rel table with mRR and mCE; the lowest measured error of each column in bold."""
    sev = report["severities"]
    cols = columns(report["conditions"], sev)
    methods = report["methods"]
    best = {}
    for c in cols:
        vals = [(report["cells"][m].get("/".join(c), {}).get("t_rel") or {}).get("mean") for m in methods]
        vals = [(v, m) for v, m in zip(vals, methods) if v is not None and not report["status"][m].get(c[0])]
        best[c] = min(vals)[1] if vals else None
    lines = [r"\begin{table*}[t]", r"\centering", r"\scriptsize",
             r"\caption{Robustness: KITTI $t_\mathrm{rel}$ (\%) per condition (" + _tex(", ".join(sev)) +
             r"), mean $\pm$ std over training seeds; mRR / mCE over conditions.}",
             r"\begin{tabular}{l" + "c" * (len(cols) + 2) + "}", r"\toprule",
             "Method & " + " & ".join(_tex(column_name(c, sev)) for c in cols) + r" & mRR & mCE \\", r"\midrule"]
    for m in methods:
        cells = []
        for c in cols:
            t = _tex(cell_text(report, m, c, "t_rel"))
            cells.append(r"\textbf{" + t + "}" if best[c] == m else t)
        s = report["summary"]["t_rel"][m]
        lines.append(_tex(report["labels"][m]) + " & " + " & ".join(cells) +
                     f" & {_tex(_mean_text(s, 'mRR'))} & {_tex(_mean_text(s, 'mCE'))} " + r"\\")
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table*}"]
    return "\n".join(lines) + "\n"


def csv_text(report: dict[str, Any]) -> str:
    """One row per method; per cell mean, std and n of t_rel and ATE*, then RR/CE per condition and mRR/mCE."""
    sev = report["severities"]
    cols = columns(report["conditions"], sev)
    corrupted = [c for c in report["conditions"] if c != conditions.CLEAN]
    head = ["method", "sensors", "replicates"]
    for metric in UNITS:
        for c in cols:
            name = column_name(c, sev)
            head += [f"{metric}[{name}]", f"{metric}_std[{name}]", f"{metric}_n[{name}]"]
        head += [f"{metric}_rr[{c}]" for c in corrupted] + [f"{metric}_ce[{c}]" for c in corrupted]
        head += [f"{metric}_mRR", f"{metric}_mCE", f"{metric}_mean_conditions"]
    head += [f"seconds[{column_name(c, sev)}]" for c in cols]
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(head)
    for m in report["methods"]:
        row: list[Any] = [report["labels"][m], " ".join(report["sensors"][m]), " ".join(report["replicates"][m])]
        for metric in UNITS:
            for c in cols:
                why = report["status"][m].get(c[0])
                agg = report["cells"][m].get("/".join(c), {}).get(metric) or {}
                row += [why or agg.get("mean"), agg.get("std") if _spread(agg) else None, agg.get("n")]
            s = report["summary"][metric][m]
            row += [s["rr"].get(c) for c in corrupted] + [s["ce"].get(c) for c in corrupted] + [s["mRR"], s["mCE"],
                                                                                                 s.get("mRR_n")]
        row += [report["cells"][m].get("/".join(c), {}).get("seconds") for c in cols]
        w.writerow(["" if v is None else v for v in row])
    return buf.getvalue()


def heatmap(report: dict[str, Any], path: Path) -> None:
    """Methods × conditions, colour = t_rel (ATE* where no sequence reaches 100 m) on a logarithmic scale over the
    finite positive values (one cell of 68 % beside many of 1 % would wash the rest out on a linear one), the colour
    bar labelled with the metric, its unit and the scale; n/a cells grey. Each cell has the same size whatever the
    method names: the labels, title and colour bar are added around the cells (the image is cropped to them)."""
    import numpy as np
    from matplotlib.colors import LogNorm
    from matplotlib.ticker import FuncFormatter

    from admbench.eval.plots import _pyplot

    plt = _pyplot()

    sev = report["severities"]
    cols = columns(report["conditions"], sev)
    methods = report["methods"]
    metric = "t_rel" if any((report["cells"][m].get("clean/-", {}).get("t_rel") or {}).get("mean") is not None
                            for m in methods) else "ate"
    grid = np.full((len(methods), len(cols)), np.nan)
    for i, m in enumerate(methods):
        for j, c in enumerate(cols):
            if report["status"][m].get(c[0]):
                continue
            v = (report["cells"][m].get("/".join(c), {}).get(metric) or {}).get("mean")
            grid[i, j] = np.nan if v is None else v
    # the cells set the figure's size (0.75 x 0.45 in each, and room for the colour bar); the layout is named here,
    # not taken from rcParams (evo's plot settings switch on an engine): none, so long method names do not squeeze
    # the cells, and savefig's tight box takes the labels, title and colour bar's label in whole
    fig, ax = plt.subplots(figsize=(1.6 + 0.75 * len(cols), 1.0 + 0.45 * len(methods)), layout="none")
    cmap = plt.get_cmap("viridis_r").with_extremes(bad="#d0d0d0")
    finite = grid[np.isfinite(grid) & (grid > 0)]
    norm = LogNorm(vmin=finite.min(), vmax=max(finite.max(), finite.min() * 1.01)) if finite.size else None
    shown = np.where(grid > 0, grid, np.nan) if norm is not None else grid   # a zero has no place on a log scale
    im = ax.imshow(np.ma.masked_invalid(shown), cmap=cmap, aspect="auto", norm=norm)
    ax.grid(False)
    for i in range(len(methods)):
        for j in range(len(cols)):
            value = grid[i, j]
            dark = not np.isnan(shown[i, j]) and im.norm(shown[i, j]) > 0.6   # viridis_r: high values are dark
            ax.text(j, i, "n/a" if np.isnan(value) else f"{value:.3g}", ha="center", va="center", fontsize=7,
                    color="white" if dark else "black")
    ax.set_xticks(range(len(cols)), [column_name(c, sev) for c in cols], rotation=60, ha="right", fontsize=7)
    ax.set_yticks(range(len(methods)), [report["labels"][m] for m in methods], fontsize=7)
    title, unit = UNITS[metric]
    bar = fig.colorbar(im, ax=ax, label=f"{title} ({unit}, log scale)" if norm is not None else f"{title} ({unit})")
    bar.ax.tick_params(labelsize=7)
    if norm is not None:   # plain numbers (0.5, 1, 10), not powers of ten
        bar.ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    bar.ax.yaxis.label.set_size(8)
    ax.set_title(f"{title} per condition ({', '.join(sev)})", fontsize=9)
    write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=120, format="png", bbox_inches="tight"))
    plt.close(fig)


def write_all(report: dict[str, Any], out: Path) -> dict[str, Path]:
    """Every table file; robustness.json last (present = the summary of a finished run)."""
    out = Path(out)
    paths = {"md": out / "robustness.md", "tex": out / "robustness.tex", "csv": out / "robustness.csv",
             "png": out / "robustness_heatmap.png", "json": out / "robustness.json"}
    write_text_atomic(paths["md"], markdown(report))
    write_text_atomic(paths["tex"], latex(report))
    write_text_atomic(paths["csv"], csv_text(report))
    heatmap(report, paths["png"])
    write_text_atomic(paths["json"], json_io.dumps(report, indent=1))
    return paths
