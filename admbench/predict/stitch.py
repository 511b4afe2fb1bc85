"""Whole-sequence prediction: windows stitched into one trajectory, router weights per frame.

Windows of T steps start at frames 0, T, 2T, ...; the last window is aligned to the end of the
sequence and only its new steps are kept, so every step is predicted exactly once and the chained
relative motions form one consistent trajectory starting at the ground-truth pose of frame 0.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch

from admbench.device import model_device, to_model_batch
from admbench.geometry.se3 import accumulate, translation_euler_to_pose
from admbench.windows.dataset import WindowDataset
from admbench.windows.motion_frame import from_body


@dataclass
class SequencePrediction:
    name: str
    poses: np.ndarray  #: (N, 4, 4) predicted T_world_body, frame 0 = ground truth frame 0
    gt: np.ndarray  #: (N, 4, 4)
    weights: dict[str, np.ndarray]  #: branch -> (N, S) router weights (row 0 = NaN: no step ends at frame 0)
    sensors: list[str]
    seconds: float


def window_starts(n_frames: int, window: int) -> list[tuple[int, int, int]]:
    """(start, steps, first_new_step) covering steps 1..n-1 once; short sequences get one shorter window."""
    steps_total = n_frames - 1
    if steps_total < 1:
        return []
    window = min(window, steps_total)
    out, start = [], 0
    while start + window <= steps_total:
        out.append((start, window, 0))
        start += window
    if start < steps_total:  # tail: last full window, keep only its new steps
        last = steps_total - window
        out.append((last, window, start - last))
    return out


@torch.no_grad()
def predict_sequence(model: torch.nn.Module, data: WindowDataset, store_index: int, sequence: str,
                     window: int, batch_size: int = 8, device: torch.device | str | None = None) -> SequencePrediction:
    """Predict one sequence of a store with the dataset's sensors and normalisation.

    Inputs go to ``device`` (default: the model's own device) through `batch_to_device`.
    """
    model.eval()
    device = model_device(model) if device is None else device
    view = data.store(store_index)[sequence]
    lo, hi = data.frame_range(store_index, sequence)   # a held-in validation part: its frames only
    n = hi - lo
    gt = view.read("pose", lo, hi)
    plan = window_starts(n, window)
    rel = np.zeros((n - 1, 4, 4))
    sensors = list(model.sensors)
    weights = {b: np.full((n, len(sensors)), np.nan) for b in ("translation", "rotation")}
    t0 = time.perf_counter()
    for i in range(0, len(plan), batch_size):
        chunk = plan[i:i + batch_size]
        items = [data.load(store_index, sequence, lo + s, steps) for s, steps, _ in chunk]
        batch = {"inputs": {k: torch.stack([it["inputs"][k] for it in items]) for k in items[0]["inputs"]},
                 "valid": {k: torch.stack([it["valid"][k] for it in items]) for k in items[0]["valid"]}}
        inputs, _ = to_model_batch(batch, device)
        out = model(inputs)
        trans = out["translation"].double().cpu().numpy()
        euler = out["euler"].double().cpu().numpy()
        for j, (start, steps, first_new) in enumerate(chunk):
            sl = slice(start + first_new, start + steps)
            rel[sl] = translation_euler_to_pose(trans[j, first_new:], euler[j, first_new:])
            for branch in weights:
                weights[branch][start + first_new + 1:start + steps + 1] = (
                    out["weights"][branch][j, first_new:].double().cpu().numpy())
    poses = accumulate(from_body(rel, data.pose_frames[store_index]), gt[0])   # back to the dataset's frame
    return SequencePrediction(sequence, poses, gt, weights, sensors, time.perf_counter() - t0)


def predict_all(model: torch.nn.Module, data: WindowDataset, window: int,
                say: Callable[[str], None] | None = None) -> list[SequencePrediction]:
    """Predict every sequence of a dataset; ``say`` gets one progress line per sequence (name, frames, rate)."""
    preds, names = [], data.sequence_names
    for k, (si, name) in enumerate(names, 1):
        t0 = time.perf_counter()
        preds.append(predict_sequence(model, data, si, name, window))
        if say is not None:
            frames = len(preds[-1].poses)
            say(f"predicted {name} ({k}/{len(names)}): {frames} poses, "
                f"{frames / max(time.perf_counter() - t0, 1e-9):.1f} frames/s")
    return preds
