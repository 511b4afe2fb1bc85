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


def test_cells_of_half_and_one_percent_differ_beside_68_percent_and_n_a_stays_grey(tmp_path, monkeypatch):
    """The rendered pixels: 0.5 % and 1.0 % get clearly different colours though a 68 % cell shares the scale (on a
    linear 0.5..68 scale they would be 0.007 of the colour map apart); an n/a cell is grey; the colour bar says
    the metric, unit and scale."""
    import matplotlib.figure
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from admbench.benchmark.render import heatmap

    saved = []
    real = matplotlib.figure.Figure.savefig

    def savefig(self, *args, **kwargs):
        saved.append(self)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", savefig)
    cells = {"clean/-": {"t_rel": {"mean": 0.5}}, "lidar-dropout/light": {"t_rel": {"mean": 1.0}},
             "lidar-dropout/heavy": {"t_rel": {"mean": 68.0}}}
    report = {"severities": ["light", "heavy"], "conditions": ["lidar-dropout"], "methods": ["m", "o"],
              "status": {"m": {}, "o": {}}, "cells": {"m": cells, "o": {}}, "labels": {"m": "method", "o": "other"}}
    heatmap(report, tmp_path / "h.png")
    fig = saved[0]
    ax, bar = fig.axes
    canvas = FigureCanvasAgg(fig)   # the figure is closed once written: drawn again, at its own size
    canvas.draw()
    pixels = np.asarray(canvas.buffer_rgba())[..., :3].astype(float) / 255
    height = pixels.shape[0]

    def colour(row: int, col: int) -> np.ndarray:   # off the cell's centre, where its number is written
        x, y = ax.transData.transform((col + 0.3, row + 0.3))
        return pixels[int(height - y), int(x)]

    half, one, most, missing = colour(0, 0), colour(0, 1), colour(0, 2), colour(1, 0)
    assert np.abs(half - one).max() > 0.15, (half, one)
    assert np.abs(one - most).max() > 0.15, (one, most)
    np.testing.assert_allclose(missing, [0xd0 / 255] * 3, atol=0.02)
    assert bar.get_ylabel() == "t_rel (%, log scale)"


def test_long_method_names_do_not_squeeze_the_cells(tmp_path, monkeypatch):
    """The cells keep their size beside a long method name (the image grows around them), where a layout engine
    had shrunk them to a sliver and cut off the title and the colour bar's label."""
    import matplotlib.figure

    from admbench.benchmark.render import heatmap

    saved = []
    real = matplotlib.figure.Figure.savefig

    def savefig(self, *args, **kwargs):
        saved.append(self)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", savefig)
    widths = []
    for label in ("m", "gyro + scan alignment (no learning), a long method name"):
        cells = {"clean/-": {"t_rel": {"mean": 1.0}}, "lidar-dropout/heavy": {"t_rel": {"mean": 68.0}}}
        report = {"severities": ["heavy"], "conditions": ["lidar-dropout"], "methods": ["m"], "status": {"m": {}},
                  "cells": {"m": cells}, "labels": {"m": label}}
        heatmap(report, tmp_path / "h.png")
        fig = saved[-1]
        widths.append(fig.axes[0].get_position().width * fig.get_figwidth())
    assert abs(widths[0] - widths[1]) < 1e-6, widths
