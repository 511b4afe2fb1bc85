"""The routing experiment over several training seeds: per-seed answers and their spread.

One seed's weight ratio is one draw: it moves with the seed and with the CPU's kernels. Run over a
seed set, each seed is a complete routing experiment in ``OUT/seed-N/`` and ``OUT/routing_seeds.json``
holds, per model and branch, every seed's router weight of the degraded sensor (clean, degraded, ratio)
and drift, their aggregate (mean, std, min, max, n), and what held in every seed (the ratio below 1,
the degradation-trained twin's drift gap below the clean-trained one's).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

from admbench import json_io
from admbench.atomic import write_text_atomic
from admbench.seed_sets import aggregate, read_seed_set, seed_folder, write_seed_set
from admbench.sensor_sets import SENSOR_NAMES

#: The per-seed aggregate file of a routing seed set.
RESULT_FILE = "routing_seeds.json"
MODELS = ("degradation-trained", "clean-trained")
BRANCHES = ("translation", "rotation")


def _per_seed_run(path: Path | None, seed: int) -> Path | None:
    """A run for ``seed``: the matching member of a training seed set, or the single run itself."""
    if path is None:
        return None
    return seed_folder(path, seed) if read_seed_set(path) is not None else Path(path)


def summarise(per_seed: dict[int, dict]) -> dict:
    """Per model and branch: each seed's weights and drift, their aggregate, and what held in every seed."""
    out: dict = {"seeds": sorted(per_seed), "models": {}, "headline": {}}
    for model in MODELS:
        weights = {}
        for branch in BRANCHES:
            weights[branch] = {key: {"per_seed": {s: r["models"][model]["weights"][branch][key]
                                                  for s, r in per_seed.items()}}
                               for key in ("clean", "degraded", "ratio")}
            for entry in weights[branch].values():
                entry["aggregate"] = aggregate(entry["per_seed"].values())
        drift = {cond: {"per_seed": {s: r["models"][model]["drift"][cond]["t_rel_percent"]
                                     for s, r in per_seed.items()}} for cond in ("clean", "degraded")}
        for entry in drift.values():
            entry["aggregate"] = aggregate(entry["per_seed"].values())
        out["models"][model] = {"weights": weights, "t_rel_percent": drift}
    gaps = {model: {s: r["headline"]["t_rel_gap_percent"][model] for s, r in per_seed.items()} for model in MODELS}
    ratios = {b: out["models"]["degradation-trained"]["weights"][b]["ratio"]["per_seed"] for b in BRANCHES}
    finite = lambda v: isinstance(v, (int, float)) and math.isfinite(v)  # noqa: E731
    sensors = {r["headline"].get("sensor", "imu") for r in per_seed.values()}
    if len(sensors) > 1:
        raise ValueError(f"routing seeds degrade different sensors: {sorted(sensors)}")
    out["headline"] = {
        "sensor": sensors.pop() if sensors else None,
        "weight_ratio": {b: aggregate(v.values()) for b, v in ratios.items()},
        "t_rel_gap_percent": {m: aggregate(v.values()) for m, v in gaps.items()},
        "in_every_seed": {
            **{f"weight_falls_{b}": all(finite(r) and r < 1.0 for r in v.values()) for b, v in ratios.items()},
            # a gap read back as null (no 100 m segment: no t_rel) holds no claim, as NaN did
            "degradation_trained_gap_smaller": all(finite(gaps["degradation-trained"][s]) and finite(
                gaps["clean-trained"][s]) and gaps["degradation-trained"][s] < gaps["clean-trained"][s]
                for s in per_seed)},
    }
    return out


def run_routing_seeds(store: Path, out: Path, seeds: Sequence[int], *, setup, train_sequences: Sequence[str],
                      test_sequences: Sequence[str], init_from: Path | None = None, clean_run: Path | None = None,
                      test_store: Path | None = None, device: str | None = None,
                      log: Callable[[str], None] = print) -> dict:
    """Run the routing experiment once per seed into ``out/seed-N`` (a finished seed is reused) and summarise.

    ``init_from`` / ``clean_run`` may be training seed sets (each seed uses its own member) or single runs."""
    from admbench.experiments.routing import run_routing_experiment
    from admbench.ownership import write_marker

    out = Path(out)
    seeds = [int(s) for s in seeds]
    out.mkdir(parents=True, exist_ok=True)
    write_marker(out, "routing-seed-set", seeds=seeds)
    done = set((read_seed_set(out) or {}).get("complete", []))
    write_seed_set(out, seeds, sorted(done & set(seeds)), experiment="routing")
    per_seed: dict[int, dict] = {}
    for seed in seeds:
        folder = seed_folder(out, seed)
        seed_setup = replace(setup, seed=seed)
        previous = _finished(folder, seed_setup) if seed in done else None
        if previous is not None:
            log(f"seed {seed}: {folder} (finished with this setup, reused)")
            per_seed[seed] = previous
            continue
        log(f"seed {seed}: {folder}")
        per_seed[seed] = run_routing_experiment(
            store, folder, train_sequences=train_sequences, test_sequences=test_sequences,
            setup=seed_setup, init_from=_per_seed_run(init_from, seed),
            clean_run=_per_seed_run(clean_run, seed), test_store=test_store, device=device, log=log)
        done.add(seed)
        write_seed_set(out, seeds, sorted(done & set(seeds)), experiment="routing")
    result = summarise(per_seed)
    write_text_atomic(out / RESULT_FILE, json_io.dumps(result, indent=2))
    return result


def _finished(folder: Path, setup) -> dict | None:
    """The routing.json of a finished seed when it was made with ``setup`` (else None: run it again)."""
    from dataclasses import asdict

    try:
        result = json.loads((folder / "routing.json").read_text())
    except (OSError, ValueError):
        return None
    return result if result.get("setup") == json.loads(json.dumps(asdict(setup))) else None


def report_lines(result: dict) -> list[str]:
    """The aggregate in a few lines: mean ± std (min-max, n) of each ratio and gap, and what held in every seed."""
    fmt = lambda a: (f"{a['mean']:.3f} ± {a['std']:.3f} ({a['min']:.3f}–{a['max']:.3f}, n={a['n']})"  # noqa: E731
                     if a["n"] else "no finite value")
    h = result["headline"]
    lines = [f"seeds {', '.join(map(str, result['seeds']))}:"]
    sensor = SENSOR_NAMES.get(h.get("sensor"), h.get("sensor"))
    lines += [f"  {sensor} router weight ratio degraded/clean, degradation-trained, {b}: {fmt(a)}"
              for b, a in h["weight_ratio"].items()]
    lines += [f"  t_rel gap degraded - clean (points), {m}: {fmt(a)}" for m, a in h["t_rel_gap_percent"].items()]
    lines += [f"  in every seed: {k.replace('_', ' ')}: {'yes' if v else 'no'}" for k, v in h["in_every_seed"].items()]
    return lines

