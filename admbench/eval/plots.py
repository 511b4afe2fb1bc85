"""Plots (PNG, PDF or SVG): trajectories in their ground plane, the same coloured by position error (evo's
plot module), and drift per segment length.

Each writer returns the `PlotFile`s it wrote, so a command can say what it wrote and why a plot is empty.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from admbench.eval.association import DEFAULT_MAX_DIFF_S, match
from admbench.eval.kitti_drift import LENGTHS_M, MIN_BIN_COUNT, kitti_drift, pool
from admbench.eval.plot_plane import axes_of, widest_plane

PLOT_FORMATS = ("png", "pdf", "svg")
#: Where an empty plot states why (axes fraction), in grey so that it reads as a note, not as data.
_NOTE_STYLE = dict(ha="center", va="center", fontsize=9, color="0.35", wrap=True)


@dataclass(frozen=True)
class PlotFile:
    """A plot written, and the note it carries (why it is empty, or what it shows little of)."""

    path: Path
    note: str = ""
    empty: bool = False

    def describe(self) -> str:
        """One line for the terminal: `wrote PATH`, with the plot's note."""
        return f"wrote {self.path}" + (f" (empty: {self.note})" if self.empty else f" ({self.note})" if self.note
                                       else "")


def _pyplot():
    """matplotlib's pyplot on the Agg backend, in admbench's one figure style (`admbench.eval.plot_style`, set
    again on every call: whatever restyled matplotlib since, evo's plot module among them, is undone). admbench
    only writes image files, so a display backend named in ``MPLBACKEND`` (even one that does not exist, which
    would fail matplotlib's import) is not used."""
    import os

    from admbench.eval import plot_style

    given = os.environ.pop("MPLBACKEND", None)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    finally:
        if given is not None:
            os.environ["MPLBACKEND"] = given
    plot_style.apply()
    return plt


def _safe(name: str) -> str:
    return name.replace("/", "_")


def _check_format(fmt: str) -> None:
    if fmt not in PLOT_FORMATS:
        from admbench.errors import ConfigError

        raise ConfigError(f"plot format must be one of {', '.join(PLOT_FORMATS)}, got {fmt!r}")


def _plane_of(planes, seq: str, gt_poses: np.ndarray) -> str:
    if isinstance(planes, str):
        return planes
    return (planes or {}).get(seq) or widest_plane(gt_poses)


def trajectory_figure(gt: np.ndarray, estimates: dict[str, np.ndarray], plane: str, title: str,
                      size: float = 6.0, dpi: int = 100):
    """A figure of the ground truth (black) and each estimate, projected on ``plane`` (`xz`, `xy`, `yz`)."""
    plt = _pyplot()
    i, j = axes_of(plane)
    fig, ax = plt.subplots(figsize=(size, size), dpi=dpi)
    ax.plot(gt[:, i, 3], gt[:, j, 3], "k-", lw=1.5, label="ground truth")
    for label, poses in estimates.items():
        ax.plot(poses[:, i, 3], poses[:, j, 3], lw=1.0, label=label)
    ax.set_xlabel(f"{plane[0]} (m)")
    ax.set_ylabel(f"{plane[1]} (m)")
    ax.set_title(f"{title} ({plane[0]}–{plane[1]} plane)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return fig


def plot_trajectories(gt: dict, methods: dict[str, dict], out_dir: str | Path, fmt: str = "png",
                      planes: dict[str, str] | str | None = None) -> list[PlotFile]:
    """One plot per sequence with the ground truth and every method, in the sequence's plane from ``planes``
    (`admbench.eval.plot_plane.choose_planes`; by default the widest plane of the ground truth)."""
    _check_format(fmt)
    plt = _pyplot()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    sequences = list(dict.fromkeys(s for preds in methods.values() for s in preds))
    for seq in sequences:
        g = _poses(gt[seq])
        estimates = {m: _poses(preds[seq]) for m, preds in methods.items() if seq in preds}
        fig = trajectory_figure(g, estimates, _plane_of(planes, seq, g), f"sequence {seq}")
        path = out_dir / f"trajectory_{_safe(seq)}.{fmt}"
        fig.savefig(path, dpi=120, bbox_inches="tight")
        plt.close(fig)
        written.append(PlotFile(path))
    return written


def error_figure(method: str, seq: str, ref, est, errors: np.ndarray, plane: str):
    """The estimate coloured by its raw ATE per pose (evo's `traj_colormap`), the ground truth dashed."""
    from evo.tools import plot as evo_plot

    plt = _pyplot()
    mode = evo_plot.PlotMode[plane]
    fig = plt.figure(figsize=(6, 6))
    ax = evo_plot.prepare_axis(fig, mode)
    evo_plot.traj(ax, mode, ref, style="--", color="gray", label="ground truth")
    evo_plot.traj_colormap(ax, est, errors, mode, min_map=float(errors.min()), max_map=float(errors.max()),
                           title=f"{method}, sequence {seq}", fig=fig)
    colourbar = next(a for a in fig.axes if a is not ax)
    colourbar.set_ylabel("ATE raw per pose (m)")
    ax.set_xlabel(f"{plane[0]} (m)")
    ax.set_ylabel(f"{plane[1]} (m)")
    ax.set_aspect("equal", adjustable="datalim")   # as the trajectory plot: a near-straight path keeps a square box
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return fig


def plot_trajectory_errors(gt: dict, methods: dict[str, dict], out_dir: str | Path, fmt: str = "png",
                           max_diff_s: float = DEFAULT_MAX_DIFF_S, offset_s: float = 0.0,
                           planes: dict[str, str] | str | None = None) -> list[PlotFile]:
    """Per method and sequence: the estimate coloured by its raw ATE per pose (m), evo's colormap.

    Both trajectories are rebased at their first pose, as for the raw ATE; the plane is the sequence's from
    ``planes`` (by default the widest plane of the ground truth).
    """
    from admbench.eval import evo_metrics

    _check_format(fmt)
    plt = _pyplot()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for method, preds in methods.items():
        for seq, traj in preds.items():
            m = match(traj, gt[seq], max_diff_s=max_diff_s, offset_s=offset_s, name=seq)
            ape, ref, est = evo_metrics.ape_metric(m.gt.poses, m.pred.poses, "none")
            fig = error_figure(method, seq, ref, est, ape.error, _plane_of(planes, seq, m.gt.poses))
            path = out_dir / f"trajectory_error_{_safe(method)}_{_safe(seq)}.{fmt}"
            fig.savefig(path, dpi=120, bbox_inches="tight")
            plt.close(fig)
            written.append(PlotFile(path))
    return written


def _drift_note(bins: dict[str, list[dict]], segments: int) -> str:
    """Why the drift plot shows nothing, or what it shows little of ("" for a full plot)."""
    if not any(bins.values()):
        if not segments:
            return ("no drift segment: every ground-truth path is shorter than 100 m, the shortest segment of the "
                    "KITTI devkit protocol")
        return (f"no segment length with {MIN_BIN_COUNT} segments or more ({segments} segment"
                f"{'' if segments == 1 else 's'} in all); the KITTI devkit plots only such lengths")
    lengths = {b["length_m"] for v in bins.values() for b in v}
    if len(lengths) == 1:
        return (f"one segment length only ({next(iter(lengths)):g} m): the ground-truth paths are too short for "
                "longer segments")
    return ""


def drift_figure(bins: dict[str, list[dict]], note: str):
    """t_rel and r_rel against segment length on the devkit's 100-800 m axis, one line per method."""
    plt = _pyplot()
    fig, (ax_t, ax_r) = plt.subplots(1, 2, figsize=(10, 4))
    for method, rows in bins.items():
        if rows:
            lengths = [b["length_m"] for b in rows]
            ax_t.plot(lengths, [b["t_rel_percent"] for b in rows], "o-", label=method)
            ax_r.plot(lengths, [b["r_rel_deg_per_100m"] for b in rows], "o-", label=method)
    for ax, ylabel in ((ax_t, "translation error t_rel (%)"), (ax_r, "rotation error r_rel (deg/100 m)")):
        ax.set_xlabel("segment length (m)")
        ax.set_ylabel(ylabel)
        ax.set_xticks(LENGTHS_M)
        ax.set_xlim(LENGTHS_M[0] - 50, LENGTHS_M[-1] + 50)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    if note:
        if not any(bins.values()):
            for ax in (ax_t, ax_r):
                ax.set_ylim(0, 1)
        fig.text(0.5, -0.02 if any(bins.values()) else 0.5, note, **_NOTE_STYLE)
    return fig


def plot_drift_by_length(gt: dict, methods: dict[str, dict], out_dir: str | Path,
                         max_diff_s: float = DEFAULT_MAX_DIFF_S, offset_s: float = 0.0,
                         fmt: str = "png") -> PlotFile:
    """t_rel (%) and r_rel (deg/100 m) against segment length, pooled over each method's sequences.

    Poses are paired as `evaluate` pairs them (by timestamp where both sides have them). A plot without data
    (paths under 100 m) or with a single length says so in the figure and in the returned `PlotFile`."""
    _check_format(fmt)
    plt = _pyplot()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    bins, segments = {}, 0
    for method, preds in methods.items():
        pairs = [match(p, gt[s], max_diff_s=max_diff_s, offset_s=offset_s, name=s) for s, p in preds.items()]
        pooled = pool([kitti_drift(m.gt.poses, m.pred.poses) for m in pairs])
        bins[method], segments = pooled.by_length(), segments + pooled.count
    note = _drift_note(bins, segments)
    fig = drift_figure(bins, note)
    path = out_dir / f"drift_by_length.{fmt}"
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return PlotFile(path, note, empty=not any(bins.values()))


def _poses(value) -> np.ndarray:
    return getattr(value, "poses", value)


def plot_router_weights(path: str | Path, weights: dict[str, dict[str, np.ndarray]], title: str, *,
                        reference: dict[str, dict[str, np.ndarray]] | None = None, spans=(), xlabel: str = "frame",
                        height: float = 4.5, line_width: float = 1.2, title_size: float | None = None) -> Path:
    """Router weights along a sequence, one panel per branch (``weights``: branch -> sensor -> weight per frame),
    in the style of the paper's Fig. 5: frame ``spans`` (a, b) shaded, and each sensor's weight in ``reference``
    (the same model on the clean sequence) dotted in its colour. The one router-weight figure of admbench."""
    plt = _pyplot()
    sensors = list(next(iter(weights.values())))
    fig, axes = plt.subplots(len(weights), 1, figsize=(9, height), sharex=True)
    for ax, (branch, by_sensor) in zip(axes, weights.items()):
        for a, b in spans:
            ax.axvspan(a, b, color="0.85", lw=0)
        for sensor, w in by_sensor.items():
            line, = ax.plot(w, lw=line_width, label=sensor)
            if reference is not None:
                ax.plot(reference[branch][sensor], lw=0.8, ls=":", color=line.get_color())
        ax.set_ylabel(f"{branch}\nweight")
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
    axes[0].legend(ncol=len(sensors), loc="upper right", fontsize=8)
    axes[0].set_title(title, **({} if title_size is None else {"fontsize": title_size}))
    axes[-1].set_xlabel(xlabel)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
