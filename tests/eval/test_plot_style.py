"""Every figure admbench writes is in one style (`admbench.eval.plot_style`), whatever the process imported
before: evo's plot module restyles matplotlib as seaborn's darkgrid when imported (eval's error plots import it),
which had reached every later figure of a process (the drift plot after the error plots) and not the earlier ones
(the trajectory plots, the demo's figures)."""

from __future__ import annotations

import matplotlib.figure
import numpy as np
import pytest
from matplotlib.layout_engine import ConstrainedLayoutEngine

from admbench.eval import plot_style, plots
from tests.curves import curve


@pytest.fixture
def saved(monkeypatch):
    """Each figure admbench saves, as it is saved."""
    figures = []
    real = matplotlib.figure.Figure.savefig

    def savefig(self, *args, **kwargs):
        figures.append(self)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", savefig)
    return figures


def _evo_restyles_matplotlib():
    """What importing evo's plot module does to matplotlib (done again: it may have been imported before)."""
    from evo.tools import plot as evo_plot

    evo_plot.apply_settings()
    assert matplotlib.rcParams["axes.facecolor"] != "white"   # seaborn's darkgrid


def _look(fig) -> tuple:
    """What a style decides of a figure: the faces, the frame, the fonts, the layout engine."""
    ax = fig.axes[0]
    hexed = matplotlib.colors.to_hex
    ticks = ax.get_xticklabels() + ax.get_yticklabels()
    return (hexed(fig.get_facecolor()), hexed(ax.get_facecolor()), hexed(ax.spines["left"].get_edgecolor()),
            ax.spines["left"].get_linewidth(), {t.get_fontname() for t in ticks}, ax.xaxis.label.get_fontname(),
            isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine))


def _sizes(fig) -> tuple:
    """The sizes a style decides where a figure does not: the fonts of ticks, labels and title, the grid's alpha."""
    ax = fig.axes[0]
    ticks = ax.get_xticklabels() + ax.get_yticklabels()
    return ({t.get_fontsize() for t in ticks}, ax.xaxis.label.get_fontsize(), ax.title.get_fontsize(),
            ax.xaxis.get_gridlines()[0].get_alpha(), ax.get_legend().get_texts()[0].get_color())


def _write_every_figure(tmp_path, restyle: bool) -> list:
    from admbench.benchmark.render import heatmap

    gt = {"05": curve(150)}
    est = {"run": {"05": curve(150, seed=1, noise=0.2)}}
    figs = []
    for write in (lambda out: plots.plot_trajectories(gt, est, out),
                  lambda out: plots.plot_trajectory_errors(gt, est, out),
                  lambda out: plots.plot_drift_by_length(gt, est, out),
                  lambda out: plots.plot_router_weights(out / "w.png", {b: {"lidar": np.full(20, 0.6),
                                                                            "imu": np.full(20, 0.4)}
                                                                        for b in ("translation", "rotation")},
                                                        "router weights"),
                  lambda out: heatmap({"severities": ["heavy"], "conditions": ["lidar-dropout"], "methods": ["m"],
                                       "status": {"m": {}}, "labels": {"m": "method"},
                                       "cells": {"m": {"clean/-": {"t_rel": {"mean": 1.0}},
                                                       "lidar-dropout/heavy": {"t_rel": {"mean": 3.0}}}}},
                                      out / "h.png")):
        if restyle:
            _evo_restyles_matplotlib()
        figs.append(write(tmp_path))
    return figs


def test_every_figure_has_the_shared_style_even_after_evo_restyled_matplotlib(tmp_path, saved):
    _write_every_figure(tmp_path, restyle=True)
    assert len(saved) == 5
    looks = [_look(fig) for fig in saved]
    assert looks[0] == ("#ffffff", "#ffffff", "#000000", 0.8, {"DejaVu Sans"}, "DejaVu Sans", False), looks[0]
    for fig, look in zip(saved, looks):
        assert look == looks[0], (fig.axes[0].get_title(), look, looks[0])


def test_a_figure_looks_the_same_before_and_after_evo_is_imported(tmp_path, saved):
    from admbench.eval.plots import trajectory_figure

    gt = curve(50)
    before = trajectory_figure(gt, {"run": gt}, "xz", "a")
    _evo_restyles_matplotlib()
    after = trajectory_figure(gt, {"run": gt}, "xz", "a")
    assert _look(before) == _look(after) and _sizes(before) == _sizes(after)
    assert _sizes(after)[:4] == ({plot_style.STYLE["xtick.labelsize"]}, plot_style.STYLE["axes.labelsize"],
                                 plot_style.STYLE["axes.titlesize"], plot_style.STYLE["grid.alpha"])
