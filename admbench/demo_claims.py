"""What the demo may claim: its learned figures as the range measured over seeds and CPU kernel settings.

One seed on one CPU is one draw (training's last bits follow the CPU's kernels and a few epochs amplify
them), so the demo's summary states each learned headline as the range `scripts/demo_spread.py` measured
(package data `eval/data/demo_spread.json`: every run's figures, the seeds, the kernel settings, the
machine), places this run's value in it, and words only what held in every measured run.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

#: What a learned figure of the demo depends on: the model, what it is fed, how it is trained and predicted, its
#: configs and the demo's own recipe. A spread measured with other code here is not cited.
LEARNED_PATH = ("models", "windows", "train", "predict", "checkpoints", "config", "configs", "degrade", "geometry",
                "eval/evaluate.py", "eval/kitti_drift.py", "eval/evo_metrics.py", "eval/metrics.py",
                "eval/association.py", "eval/pose_errors.py", "eval/trajectory_io.py", "demo.py")


def code_fingerprint(root: Path | None = None) -> str:
    """`admbench.digests.code_digest` of the learned path (`LEARNED_PATH`): rewording a docstring keeps a
    measurement cited, changing a line of code does not."""
    from admbench.digests import code_digest

    return code_digest(LEARNED_PATH, root)

#: The headline figures of `scripts/demo_spread.py`, with how each reads in a sentence.
FIGURES = {
    "heldout_t_rel_percent": "held-out pooled t_rel of the fine-tuned model (%)",
    "heldout_r_rel_deg_per_100m": "held-out pooled r_rel of the fine-tuned model (deg/100 m)",
    "heldout_ate_m": "held-out mean ATE of the fine-tuned model (m)",
    "ratio_rotation_degradation_trained": "IMU weight degraded/clean, rotation branch, degradation-trained twin",
    "ratio_translation_degradation_trained": "IMU weight degraded/clean, translation branch, degradation-trained twin",
    "ratio_rotation_clean_trained": "IMU weight degraded/clean, rotation branch, clean-trained model",
    "ratio_translation_clean_trained": "IMU weight degraded/clean, translation branch, clean-trained model",
    "t_rel_gap_degradation_trained": "t_rel degraded - clean (points), degradation-trained twin",
    "t_rel_gap_clean_trained": "t_rel degraded - clean (points), clean-trained model",
}


def measured_spread() -> dict[str, Any] | None:
    """The packaged spread measurement, or None when the package has none."""
    path = resources.files("admbench.eval").joinpath("data/demo_spread.json")
    if not path.is_file():
        return None
    return json.loads(path.read_text(encoding="utf-8"))


def figures_of(summary: dict[str, Any]) -> dict[str, float]:
    """The headline figures of one demo summary (the same flat names the spread records)."""
    model = next(v for k, v in summary["kitti_test"].items() if k.startswith("ADM-Fusion"))
    r = summary["routing_headline"]
    out = {"heldout_t_rel_percent": model["t_rel_percent"], "heldout_r_rel_deg_per_100m": model["r_rel_deg_per_100m"],
           "heldout_ate_m": model["ate_raw_m"]}
    for branch in ("rotation", "translation"):
        out[f"ratio_{branch}_degradation_trained"] = r["weights"][branch]["ratio"]
        out[f"ratio_{branch}_clean_trained"] = r["weights_clean_trained"][branch]["ratio"]
    for who, key in (("degradation_trained", "drift"), ("clean_trained", "drift_clean_trained")):
        for cond in ("clean", "degraded"):
            out[f"t_rel_{cond}_{who}"] = r[key][cond]["t_rel_percent"]
    for who, gap in r["t_rel_gap_percent"].items():
        out[f"t_rel_gap_{who.replace('-', '_')}"] = gap
    return out


def held_in_every_run(runs: list[dict[str, float]]) -> dict[str, bool]:
    """The qualitative claims, each true only when it held in every measured run."""
    return {
        "imu_rotation_weight_falls_for_degradation_trained_twin":
            all(r["ratio_rotation_degradation_trained"] < 1.0 for r in runs),
        "degradation_trained_twin_falls_further_than_clean_trained":
            all(r["ratio_rotation_degradation_trained"] < r["ratio_rotation_clean_trained"] for r in runs),
        "degradation_moves_degradation_trained_twin_less":
            all(r["t_rel_gap_degradation_trained"] < r["t_rel_gap_clean_trained"] for r in runs),
    }


def comparable_settings(settings: dict[str, Any]) -> dict[str, Any]:
    """Demo settings without the training seed (the spread varies it)."""
    return {k: v for k, v in json.loads(json.dumps(settings)).items() if k != "train_seed"}


def claims(this_run: dict[str, float], spread: dict[str, Any] | None,
           settings: dict[str, Any] | None = None) -> dict[str, Any]:
    """The summary's `claims`: ranges over the packaged runs, this run's place in them, and sentences.

    The ranges are not this run's: they are read from the packaged record (`measured_spread`), measured on the
    machine it names; ``cited_from`` says so. ``settings``: this run's demo settings; a spread measured with other
    settings, or with other code (`code_fingerprint`), is not cited."""
    if spread is None:
        return {"cited": False, "statements": ["no spread measurement is packaged: every figure is one run"]}
    if settings is not None and spread.get("demo_settings") is not None \
            and comparable_settings(settings) != comparable_settings(spread["demo_settings"]):
        return {"cited": False, "statements": ["the packaged spread was measured with other demo settings: "
                                               "every figure of this run is one run"]}
    fingerprint = code_fingerprint()
    if spread.get("code_fingerprint") != fingerprint:
        return {"cited": False, "code_fingerprint": fingerprint,
                "statements": [f"the packaged spread was measured with other code (fingerprint "
                               f"{str(spread.get('code_fingerprint'))[:12]}, this code {fingerprint[:12]}): every "
                               "figure of this run is one run"]}
    runs = list(spread["runs"].values())
    where = (f"{len(runs)} runs (training seed, CPU kernel setting): "
             + ", ".join(f"{r['seed']}/{r['setting']}" for r in runs))
    ranges = {f: [min(r[f] for r in runs), max(r[f] for r in runs)] for f in FIGURES}
    within = {f: bool(lo <= this_run[f] <= hi) for f, (lo, hi) in ranges.items() if f in this_run}
    held = held_in_every_run(runs)
    lo, hi = ranges["heldout_t_rel_percent"]
    statements = [f"held-out pooled t_rel of the fine-tuned model: {lo:.2f}-{hi:.2f} % over {where}"]
    rlo, rhi = ranges["ratio_rotation_degradation_trained"]
    if held["imu_rotation_weight_falls_for_degradation_trained_twin"]:
        statements.append(f"the degradation-trained twin's IMU rotation weight falls on degraded steps in every "
                          f"measured run ({where}), by x{rlo:.2f}-x{rhi:.2f}")
    else:
        statements.append(f"the degradation-trained twin's IMU rotation weight ratio ranged x{rlo:.2f}-x{rhi:.2f}: "
                          "it did not fall in every run")
    glo, ghi = ranges["t_rel_gap_degradation_trained"]
    clo, chi = ranges["t_rel_gap_clean_trained"]
    verb = "in every run" if held["degradation_moves_degradation_trained_twin_less"] else "not in every run"
    statements.append(f"degrading the IMU moves the degradation-trained twin's t_rel by {glo:.1f}-{ghi:.1f} points "
                      f"and the clean-trained model's by {clo:.1f}-{chi:.1f} ({verb} the smaller of the two)")
    rlo_r, rhi_r = ranges["heldout_r_rel_deg_per_100m"]
    statements.append(f"held-out pooled r_rel of the fine-tuned model: {rlo_r:.2f}-{rhi_r:.2f} deg/100 m over {where}")
    return {"cited": True, "cited_from": "admbench/eval/data/demo_spread.json (packaged; not this run's)",
            "over": where, "machine": spread.get("machine"), "code_fingerprint": fingerprint, "ranges": ranges,
            "held_in_every_run": held, "this_run_within_range": within, "statements": statements}
