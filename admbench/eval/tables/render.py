"""`render_tables`: a results spec's tables built, rendered in the chosen formats, written and plotted."""

from __future__ import annotations

from pathlib import Path

from admbench.errors import ConfigError
from admbench.eval.tables.build import build_tables
from admbench.eval.tables.csv_file import to_csv
from admbench.eval.tables.latex import to_latex
from admbench.eval.tables.markdown import to_markdown
from admbench.eval.tables.rows import Table
from admbench.eval.tables.spec import load_spec

RENDERERS = {"md": (to_markdown, ".md"), "latex": (to_latex, ".tex"), "csv": (to_csv, ".csv")}


def render_tables(spec_path: str | Path, out: str | Path | None = None, formats: str = "all",
                  include_reported: bool = True, plot_dir: str | Path | None = None,
                  plot_format: str = "png", plot_mode: str | None = None,
                  plots: list | None = None) -> tuple[list[Table], dict[str, str]]:
    """The tables of a results spec, rendered (``{file name: text}``), written to ``out`` and plotted.

    The one entry point the CLI (`eval --table`) and the demo both call. ``formats``: md, latex, csv or all.
    Trajectory plots are drawn in each sequence's ground plane (``plot_mode`` overrides); the `PlotFile`s
    written are appended to ``plots``.
    """
    from admbench.atomic import write_text_atomic

    chosen = list(RENDERERS) if formats == "all" else [formats]
    if any(f not in RENDERERS for f in chosen):
        raise ConfigError(f"--format must be one of {', '.join(RENDERERS)} or all, got {formats!r}")
    built, loaded = build_tables(load_spec(spec_path), include_reported=include_reported)
    rendered = {f"{t.layout.kind}{RENDERERS[f][1]}": RENDERERS[f][0](t) for t in built for f in chosen}
    if plot_dir is not None and loaded:
        from admbench.eval.plot_plane import choose_planes
        from admbench.eval.plots import plot_drift_by_length, plot_trajectories

        gt_all: dict = {}
        datasets: dict = {}
        for _, gt, recorded in loaded.values():
            gt_all.update(gt)
            datasets.update(recorded)
        methods = {name: pred for name, (pred, _, _) in loaded.items()}
        sequences = list(dict.fromkeys(s for pred in methods.values() for s in pred))
        planes = choose_planes(gt_all, sequences, datasets, plot_mode)
        written = plot_trajectories(gt_all, methods, plot_dir, fmt=plot_format, planes=planes)
        written.append(plot_drift_by_length(gt_all, methods, plot_dir, fmt=plot_format))
        if plots is not None:
            plots.extend(written)
    if out is not None:
        for name, text in rendered.items():
            write_text_atomic(Path(out) / name, text)
    return built, rendered
