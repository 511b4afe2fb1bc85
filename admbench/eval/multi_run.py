"""Several runs of one method (the seeds of a seed set, or prediction folders given together): each run's
metrics, and per metric their aggregate (mean, std, min, max, n; `admbench.eval.metrics.over_runs`)."""

from __future__ import annotations

import math
from typing import Any

from admbench.eval.evaluate import RESULTS_FORMAT, EvalResult
from admbench.eval.metrics import METRICS, SEGMENTS, over_runs, pooled_value
from admbench.json_io import finite_json


def _num(v) -> float:
    return math.nan if v is None else float(v)


def pooled_values(result: EvalResult) -> dict[str, float]:
    """One run's pooled value of every metric (NaN where undefined), by `metrics.pooled_value`: as the eval
    JSON's `pooled` block writes them (non-finite as null), the drift from the pooled segments."""
    out = {}
    for m in METRICS.values():
        v = pooled_value(m, result)
        out[m.key] = _num(v if m.over_sequences == SEGMENTS else finite_json(v))
    return out


def aggregate_results(results: dict[str, EvalResult]) -> dict[str, Any]:
    """Per sequence and pooled, each metric's aggregate over the runs (non-finite values counted apart)."""
    runs = list(results.values())
    names = list(runs[0].sequences) if runs else []
    seqs = {name: {k: over_runs(_num(m.value(r.sequences[name])) for r in runs) for k, m in METRICS.items()}
            for name in names}
    pooled_each = [pooled_values(r) for r in runs]
    pooled = {m: over_runs(p.get(m, math.nan) for p in pooled_each) for m in pooled_each[0]} if runs else {}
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
