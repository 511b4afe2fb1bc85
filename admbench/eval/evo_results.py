"""evo result zips (`evo.tools.file_interface.save_res_file`), one per sequence and metric, so `evo_res`
compares admbench runs with anyone's `evo_ape` / `evo_rpe --save_results` output.

Layout: ``DIR/<sequence>/{ape_raw,ape_<align>,rpe_trans,rpe_rot}.zip`` (a ``/`` in a sequence name is a
subfolder). Each zip holds evo's own Result (info, stats, per-pose errors, reference and estimate), computed
by the same evo metrics and pairing as `admbench eval`.
"""

from __future__ import annotations

from pathlib import Path

from admbench.atomic import write_atomic
from admbench.eval import evo_metrics
from admbench.eval.association import DEFAULT_MAX_DIFF_S, match


def _save(result, path: Path) -> Path:
    from evo.tools import file_interface

    write_atomic(path, lambda tmp: file_interface.save_res_file(str(tmp), result, confirm_overwrite=False))
    return path


def save_results(pred: dict, gt: dict, out_dir: str | Path, *, method: str, align: str = "se3",
                 rpe_delta: float = 1, rpe_unit: str = "frames", max_diff_s: float = DEFAULT_MAX_DIFF_S,
                 offset_s: float = 0.0) -> list[Path]:
    """Write evo result zips for every sequence of ``pred``; returns the paths written."""
    from evo.core.geometry import GeometryException

    out_dir = Path(out_dir)
    written = []
    for name, traj in pred.items():
        m = match(traj, gt[name], max_diff_s=max_diff_s, offset_s=offset_s, name=name)
        g, p = m.gt.poses, m.pred.poses
        folder = out_dir / name
        for kind in ("none",) + (() if align == "none" else (align,)):
            try:
                ape, ref, est = evo_metrics.ape_metric(g, p, kind)
            except GeometryException:
                continue  # alignment undetermined (collinear path): evo_ape would fail too
            res = ape.get_result(ref_name=f"ground truth {name}", est_name=method)
            res.info["title"] = f"APE translation ({'raw, rebased at the first pose' if kind == 'none' else kind})"
            res.info["admbench_sequence"] = name
            res.add_trajectory("reference", ref)
            res.add_trajectory(method, est)
            written.append(_save(res, folder / f"ape_{'raw' if kind == 'none' else kind}.zip"))
        for key, metric in evo_metrics.rpe_metrics(g, p, rpe_delta, rpe_unit).items():
            res = metric.get_result(ref_name=f"ground truth {name}", est_name=method)
            res.info["admbench_sequence"] = name
            written.append(_save(res, folder / f"rpe_{'trans' if key == 'translation' else 'rot'}.zip"))
    return written
