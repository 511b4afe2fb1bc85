"""The robustness heatmap's colour scale is logarithmic: one large cell does not wash out the others."""

from __future__ import annotations

import matplotlib.axes


def test_heatmap_colours_on_a_log_scale(tmp_path, monkeypatch):
    import evo.tools.plot  # noqa: F401 - its settings switch matplotlib's default layout engine (as after any eval plot)
    from matplotlib.colors import LogNorm

    from admbench.benchmark.render import heatmap

    seen = {}
    real = matplotlib.axes.Axes.imshow

    def imshow(self, data, *args, **kwargs):
        seen["norm"] = kwargs.get("norm")
        return real(self, data, *args, **kwargs)

    monkeypatch.setattr(matplotlib.axes.Axes, "imshow", imshow)
    cells = {"clean/-": {"t_rel": {"mean": 1.0}}, "lidar-dropout/heavy": {"t_rel": {"mean": 68.0}},
             "imu-noise/heavy": {"t_rel": {"mean": 1.5}}}
    report = {"severities": ["heavy"], "conditions": ["lidar-dropout", "imu-noise"], "methods": ["m"],
              "status": {"m": {}}, "cells": {"m": cells}, "labels": {"m": "method"}}
    heatmap(report, tmp_path / "h.png")
    norm = seen["norm"]
    assert isinstance(norm, LogNorm) and norm.vmin == 1.0 and norm.vmax == 68.0
    assert norm(1.5) > 0.05   # 1.5 % is told from 1 % (on a linear 1..68 scale it would be 0.007)
    assert (tmp_path / "h.png").stat().st_size > 0
