"""From cell records to the table: mean ± std over replicates, resilience (mRR) and corruption error (mCE).

For an error metric e (t_rel, ATE), in the manner of Robo3D:

- resilience of method m under condition c: RR_c = mean over severities s of e(m, clean) / e(m, c, s)
  (1 = unaffected, below 1 = worse); mRR = mean of RR_c over the non-clean conditions.
- corruption error relative to a reference method r: CE_c = Σ_s e(m, c, s) / Σ_s e(r, c, s)
  (below 1 = better than the reference); mCE = mean of CE_c.

A condition that changes none of a method's sensors leaves its input exactly the clean one: the method is not
tested there, so its RR_c and CE_c are n/a, and its mRR and mCE are means over the conditions it sees (their
count is recorded beside them: ``mRR_n``, ``mCE_n``). Counting such a condition as RR = 1 would reward blindness
(a method that reads no sensor, constant velocity, would score mRR 1.00). Where the *reference* does not see a
condition its error there is its clean error (its input is the clean one), the denominator of CE_c. A clean-only
row (KISS-ICP on raw scans) has neither. Values are means over a method's replicates
(training seeds); std is the sample standard deviation (n − 1), 0 for one replicate (`seed_sets.aggregate`,
the rule of every aggregate over seeds), where the tables show none.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from admbench.degrade import conditions
from admbench.seed_sets import aggregate

METRICS = {"t_rel": "t_rel_percent", "ate": "ate_aligned_m"}
CLEAN_KEY = (conditions.CLEAN, "-")


def resilience(clean: float | None, corrupted: Iterable[float | None]) -> float | None:
    """Mean of clean ÷ corrupted over severities (None if any value is missing or zero)."""
    vals = list(corrupted)
    if clean is None or not vals or any(v is None or v <= 0 for v in vals):
        return None
    return float(np.mean([clean / v for v in vals]))


def corruption_error(errors: Iterable[float | None], reference: Iterable[float | None]) -> float | None:
    """Σ errors ÷ Σ reference errors over the same severities (None if any value is missing)."""
    e, r = list(errors), list(reference)
    if not e or len(e) != len(r) or any(v is None for v in e + r) or sum(r) <= 0:
        return None
    return float(sum(e) / sum(r))


def over_replicates(values: list[float | None]) -> dict[str, Any]:
    """A cell's metric over its replicates: `seed_sets.aggregate`'s mean, std and n (missing values counted
    out; std is 0.0 for one replicate, and the tables show no ± there)."""
    agg = aggregate(values)
    return {"mean": agg["mean"], "std": agg["std"], "n": agg["n"]}


def cell_table(records: list[dict[str, Any]]) -> dict[str, dict[tuple[str, str], dict[str, Any]]]:
    """method key -> (condition, severity) -> {metric: aggregate, seconds: total, router_weights: mean}."""
    grouped: dict[str, dict[tuple[str, str], list[dict[str, Any]]]] = {}
    for r in records:
        grouped.setdefault(r["method"], {}).setdefault((r["condition"], r["severity"]), []).append(r)
    table: dict[str, dict[tuple[str, str], dict[str, Any]]] = {}
    for m, cells in grouped.items():
        for key, recs in cells.items():
            entry = {name: over_replicates([x["metrics"]["pooled"][field] for x in recs])
                     for name, field in METRICS.items()}
            entry["r_rel"] = over_replicates([x["metrics"]["pooled"]["r_rel_deg_per_100m"] for x in recs])
            entry["seconds"] = float(sum(x["seconds"] for x in recs))
            entry["replicates"] = sorted(x["replicate"] for x in recs)
            entry["router_weights"] = _mean_weights([x.get("router_weights") for x in recs])
            table.setdefault(m, {})[key] = entry
    return table


def _mean_weights(items: list[dict | None]) -> dict | None:
    items = [w for w in items if w]
    if not items:
        return None
    return {b: {s: float(np.mean([w[b][s] for w in items])) for s in items[0][b]} for b in items[0]}


def effective(values: dict[tuple[str, str], float | None], unaffected: bool, condition: str,
              severities: list[str]) -> list[float | None]:
    """A method's error per severity under ``condition``; an unaffected method's is its clean error."""
    levels = conditions.severities_of(condition, severities)
    if unaffected:
        return [values.get(CLEAN_KEY)] * len(levels)
    return [values.get((condition, s)) for s in levels]


def summarise(values: dict[str, dict[tuple[str, str], float | None]], names: list[str], severities: list[str],
              reference: str | None, unaffected: set[tuple[str, str]] = frozenset(),
              clean_only: set[str] = frozenset()) -> dict[str, dict[str, Any]]:
    """Per method: RR and CE per condition, mRR and mCE, for one metric (``values``: method -> cell -> mean)."""
    corrupted = [c for c in names if c != conditions.CLEAN]
    out: dict[str, dict[str, Any]] = {}
    for m, vals in values.items():
        rr, ce = {}, {}
        seen = [c for c in corrupted if (m, c) not in unaffected]
        for c in corrupted:
            if m in clean_only or (m, c) in unaffected:
                rr[c] = ce[c] = None
                continue
            mine = effective(vals, False, c, severities)
            rr[c] = resilience(vals.get(CLEAN_KEY), mine)
            if reference is not None and reference in values and reference not in clean_only:
                ref = effective(values[reference], (reference, c) in unaffected, c, severities)
                ce[c] = corruption_error(mine, ref)
            else:
                ce[c] = None
        if m in clean_only:
            seen = []
        out[m] = {"rr": rr, "ce": ce, "mRR": _mean_all([rr[c] for c in seen]), "mCE": _mean_all([ce[c] for c in seen]),
                  "mRR_n": len(seen), "mCE_n": len(seen), "conditions": len(corrupted)}
    return out


def _mean_all(values: Iterable[float | None]) -> float | None:
    vals = list(values)
    return None if not vals or any(v is None for v in vals) else float(np.mean(vals))
