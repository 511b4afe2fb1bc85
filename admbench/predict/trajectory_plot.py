"""A prediction against its ground truth as an RGB image (the validation figure training logs)."""

from __future__ import annotations

import numpy as np

from admbench.predict.stitch import SequencePrediction


def trajectory_image(pred: SequencePrediction, plane: str | None = None) -> np.ndarray:
    """Prediction vs ground truth as RGB, in ``plane`` (the dataset's ground plane, see
    `admbench.eval.plot_plane`; by default the widest plane of the ground truth)."""
    import matplotlib.pyplot as plt

    from admbench.eval.plot_plane import widest_plane
    from admbench.eval.plots import trajectory_figure

    fig = trajectory_figure(pred.gt, {"predicted": pred.poses}, plane or widest_plane(pred.gt),
                            f"sequence {pred.name}", size=4.5, dpi=80)
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    fig.canvas.draw()
    image = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return image
