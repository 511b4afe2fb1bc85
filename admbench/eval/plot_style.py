"""The one style of every figure admbench writes: eval's plots, the trajectory and router-weight figures of
predict, training and the demo, the robustness heatmap and the learning curve.

It is matplotlib's default style with the few settings below, applied (`apply`) by `admbench.eval.plots._pyplot`,
through which every admbench figure gets pyplot, so a figure looks the same whatever the process imported before
it: evo's plot module, once imported (eval's error plots import it), restyles matplotlib as seaborn's darkgrid
(grey axes, white grid lines, its own line width, font scale and layout engine), which would otherwise reach
every later figure of the process and not the earlier ones.
"""

from __future__ import annotations

from typing import Any

#: admbench's settings over matplotlib's defaults: one font family and sizes for every figure, legends small
#: enough to sit inside trajectory plots, faint grids where a plot draws one.
STYLE: dict[str, Any] = {
    "font.family": "sans-serif",
    "font.sans-serif": ["DejaVu Sans"],
    "font.size": 10.0,
    "axes.titlesize": 11.0,
    "axes.labelsize": 10.0,
    "xtick.labelsize": 9.0,
    "ytick.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "legend.loc": "best",
    "grid.alpha": 0.3,
    "axes.facecolor": "white",
    "figure.facecolor": "white",
    "savefig.facecolor": "white",
    "image.cmap": "viridis",
    "lines.linewidth": 1.5,
}


def apply() -> None:
    """Reset matplotlib's settings to its defaults and `STYLE` (the backend is kept: matplotlib's style
    mechanism leaves it alone)."""
    import matplotlib.style

    matplotlib.style.use(["default", STYLE])
