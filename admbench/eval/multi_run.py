"""Several runs of one method (the seeds of a seed set, or prediction folders given together): each run's
metrics, and per metric their aggregate (mean, std, min, max, n; `admbench.seed_sets.aggregate`)."""

from __future__ import annotations

import math
from typing import Any, Callable

from admbench.eval.evaluate import RESULTS_FORMAT, EvalResult
from admbench.json_io import finite_json
from admbench.seed_sets import aggregate

#: Per-sequence metric -> how to read it from a `SequenceResult` (None where undefined).
SEQUENCE_METRICS: dict[str, Callable[[Any], float | None]] = {
    "ate_raw_rmse_m": lambda s: s.ate_raw["rmse"],
    "ate_aligned_rmse_m": lambda s: s.ate_aligned["rmse"] if s.ate_aligned else None,
    "rpe_translation_rmse_m": lambda s: s.rpe["translation"]["rmse"],
    "rpe_rotation_rmse_deg": lambda s: s.rpe["rotation"]["rmse"],
    "t_rel_percent": lambda s: s.drift.t_rel_percent,
    "r_rel_deg_per_100m": lambda s: s.drift.r_rel_deg_per_100m,
}
#: Pooled metric -> its key in `EvalResult.to_dict()["pooled"]` (drift from the pooled segments).
POOLED_METRICS = ("ate_raw_rmse_m", "ate_aligned_rmse_m", "rpe_translation_rmse_m", "rpe_rotation_rmse_deg",
                  "t_rel_percent", "r_rel_deg_per_100m")


def _num(v) -> float:
    return math.nan if v is None else float(v)


def pooled_values(result: EvalResult) -> dict[str, float]:
    """One run's pooled metrics (NaN where undefined)."""
    pooled = result.to_dict()["pooled"]
    out = {k: _num(pooled.get(k)) for k in POOLED_METRICS if k in pooled}
    out["t_rel_percent"] = _num(result.pooled_drift.t_rel_percent)
    out["r_rel_deg_per_100m"] = _num(result.pooled_drift.r_rel_deg_per_100m)
    return out


def aggregate_results(results: dict[str, EvalResult]) -> dict[str, Any]:
    """Per sequence and pooled, each metric's aggregate over the runs (non-finite values counted apart)."""
    runs = list(results.values())
    names = list(runs[0].sequences) if runs else []
    seqs = {name: {m: aggregate(_num(get(r.sequences[name])) for r in runs) for m, get in SEQUENCE_METRICS.items()}
            for name in names}
    pooled_each = [pooled_values(r) for r in runs]
    pooled = {m: aggregate(p.get(m, math.nan) for p in pooled_each) for m in pooled_each[0]} if runs else {}
    return {"sequences": seqs, "pooled": pooled}


def multi_run_dict(results: dict[str, EvalResult], paths: dict[str, str]) -> dict[str, Any]:
    """JSON of several runs: shared `params` and `units`, `per_seed` (each run's `sequences` and `pooled`, as
    the single-run JSON, with its `path`), and `aggregate` (per sequence and pooled: mean, std, min, max, n)."""
    first = next(iter(results.values())).to_dict()
    per_seed = {}
    for label, res in results.items():
        d = res.to_dict()
        per_seed[label] = {"path": paths[label], "sequences": d["sequences"], "pooled": d["pooled"]}
    return finite_json({"admbench_results": RESULTS_FORMAT, "params": first["params"], "units": first["units"],
                         "runs": list(results), "per_seed": per_seed, "aggregate": aggregate_results(results),
                         "note": "aggregate over runs: mean, sample std (ddof=1), min, max, n of the finite values"})


def format_aggregate(agg: dict[str, Any], digits: int = 4) -> str:
    """`mean ± std (n)`, or `--` without a finite value."""
    if not agg or not agg.get("n"):
        return "--"
    return f"{agg['mean']:.{digits}f} ± {agg['std']:.{digits}f} ({agg['n']})"
