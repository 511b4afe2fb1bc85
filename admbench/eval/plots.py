"""Plots (PNG, PDF or SVG): top-view trajectories, the same coloured by position error (evo's plot module),
and drift per segment length."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from admbench.eval.association import DEFAULT_MAX_DIFF_S, match
from admbench.eval.kitti_drift import kitti_drift, pool


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


PLOT_FORMATS = ("png", "pdf", "svg")


def _safe(name: str) -> str:
    return name.replace("/", "_")


def _check_format(fmt: str) -> None:
    if fmt not in PLOT_FORMATS:
        from admbench.errors import ConfigError

        raise ConfigError(f"plot format must be one of {', '.join(PLOT_FORMATS)}, got {fmt!r}")


def plot_trajectories(gt: dict, methods: dict[str, dict], out_dir: str | Path, fmt: str = "png") -> list[Path]:
    """One top-view (x-z for KITTI's camera frame: x right, z forward) PNG per sequence with every method."""
    _check_format(fmt)
    plt = _pyplot()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    sequences = list(dict.fromkeys(s for preds in methods.values() for s in preds))
    for seq in sequences:
        fig, ax = plt.subplots(figsize=(6, 6))
        g = _poses(gt[seq])
        ax.plot(g[:, 0, 3], g[:, 2, 3], "k-", lw=1.5, label="ground truth")
        for method, preds in methods.items():
            if seq in preds:
                p = _poses(preds[seq])
                ax.plot(p[:, 0, 3], p[:, 2, 3], lw=1.0, label=method)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
        ax.set_title(f"sequence {seq}")
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(loc="best", fontsize=8)
        path = out_dir / f"trajectory_{_safe(seq)}.{fmt}"
        fig.savefig(path, dpi=120, bbox_inches="tight")
        plt.close(fig)
        written.append(path)
    return written


def plot_trajectory_errors(gt: dict, methods: dict[str, dict], out_dir: str | Path, fmt: str = "png",
                           max_diff_s: float = DEFAULT_MAX_DIFF_S, offset_s: float = 0.0) -> list[Path]:
    """Per method and sequence: the estimate's top view coloured by its raw ATE per pose (m), evo's colormap.

    Both trajectories are rebased at their first pose, as for the raw ATE; the view drops the axis along
    which the ground truth varies least (KITTI cam0: y, down; CARLA: z, up).
    """
    from evo.tools import plot as evo_plot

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
            flat = int(np.argmin(np.ptp(ref.positions_xyz, axis=0)))
            mode = {0: evo_plot.PlotMode.yz, 1: evo_plot.PlotMode.xz, 2: evo_plot.PlotMode.xy}[flat]
            fig = plt.figure(figsize=(6, 6))
            ax = evo_plot.prepare_axis(fig, mode)
            evo_plot.traj(ax, mode, ref, style="--", color="gray", label="ground truth")
            evo_plot.traj_colormap(ax, est, ape.error, mode, min_map=float(ape.error.min()),
                                   max_map=float(ape.error.max()), title=f"{method}, sequence {seq}: ATE raw (m)",
                                   fig=fig)
            ax.legend(loc="best", fontsize=8)
            path = out_dir / f"trajectory_error_{_safe(method)}_{_safe(seq)}.{fmt}"
            fig.savefig(path, dpi=120, bbox_inches="tight")
            plt.close(fig)
            written.append(path)
    return written


def plot_drift_by_length(gt: dict, methods: dict[str, dict], out_dir: str | Path,
                         max_diff_s: float = DEFAULT_MAX_DIFF_S, offset_s: float = 0.0, fmt: str = "png") -> Path:
    """t_rel (%) and r_rel (deg/100 m) against segment length, pooled over each method's sequences.

    Poses are paired as `evaluate` pairs them (by timestamp where both sides have them)."""
    _check_format(fmt)
    plt = _pyplot()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fig, (ax_t, ax_r) = plt.subplots(1, 2, figsize=(10, 4))
    for method, preds in methods.items():
        pairs = [match(p, gt[s], max_diff_s=max_diff_s, offset_s=offset_s, name=s) for s, p in preds.items()]
        bins = pool([kitti_drift(m.gt.poses, m.pred.poses) for m in pairs]).by_length()
        if not bins:
            continue
        lengths = [b["length_m"] for b in bins]
        ax_t.plot(lengths, [b["t_rel_percent"] for b in bins], "o-", label=method)
        ax_r.plot(lengths, [b["r_rel_deg_per_100m"] for b in bins], "o-", label=method)
    ax_t.set_xlabel("segment length (m)")
    ax_t.set_ylabel("translation error t_rel (%)")
    ax_r.set_xlabel("segment length (m)")
    ax_r.set_ylabel("rotation error r_rel (deg/100 m)")
    for ax in (ax_t, ax_r):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    path = out_dir / f"drift_by_length.{fmt}"
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def _poses(value) -> np.ndarray:
    return getattr(value, "poses", value)
