"""`admbench benchmark robustness` as a library call: inputs checked, cells planned and run, tables written."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from admbench.benchmark import output, render, summary
from admbench.benchmark.method_base import Inputs, Job
from admbench.benchmark.methods import build_methods
from admbench.benchmark.runner import execute, plan_cells
from admbench.degrade import conditions
from admbench.errors import AdmbenchError, ConfigError

FORMAT = 1


@dataclass
class Options:
    store: Path
    out: Path
    runs: list[Path] = field(default_factory=list)
    raw: Path | None = None
    sequences: list[str] | None = None
    seeds: list[int] | None = None
    condition_names: list[str] | None = None       #: default: every registered condition
    severities: list[str] = field(default_factory=lambda: ["moderate"])
    methods: list[str] | None = None                #: factory names; default: all
    reference: str | None = None                    #: method key; default kiss-icp where present
    prior_store: Path | None = None
    condition_seed: int = 0
    condition_seeds: list[int] | None = None        #: several condition seeds (default: [condition_seed])

    @property
    def seeds_of_conditions(self) -> list[int]:
        return list(self.condition_seeds) if self.condition_seeds else [int(self.condition_seed)]
    workers: int = 1
    engine: str = "local"                           #: "local" (forked processes) or "dask"
    dask_address: str | None = None                 #: a running Dask scheduler (else a LocalCluster)
    device: str = "auto"                            #: resolved once; the learned cells' fingerprints hold it
    overwrite: bool = False
    scenes: dict[str, Path] = field(default_factory=dict)   #: scene condition -> its store (same sequences)
    predictions: list[str] = field(default_factory=list)   #: `NAME:SENSORS=DIR` of methods run outside admbench


def _sequences(store: Path, wanted: list[str] | None) -> list[str]:
    from admbench.store import open_store

    if not Path(store).exists():
        raise AdmbenchError(f"--store {store}: no such store")
    names = open_store(store).sequences()
    if not wanted:
        return names
    missing = [q for q in wanted if q not in names]
    if missing:
        raise AdmbenchError(f"--sequences: {', '.join(missing)} not in {store} (it has {', '.join(names)})")
    return list(wanted)


def _check_scenes(scenes: dict[str, Path], store: Path, sequences: list[str]) -> None:
    """A scene's store must be another world of the same drives: the evaluated sequences, the same dataset."""
    from admbench.store import open_store

    dataset = open_store(store, verify=False).attrs.get("dataset")
    for name, path in scenes.items():
        if not Path(path).exists():
            raise AdmbenchError(f"--scene {name}={path}: no such store")
        scene = open_store(path, verify=False)
        missing = [q for q in sequences if q not in scene.sequences()]
        if missing:
            raise AdmbenchError(f"--scene {name}={path}: lacks sequence(s) {', '.join(missing)} of --store {store}")
        if scene.attrs.get("dataset") != dataset:
            raise AdmbenchError(f"--scene {name}={path}: a {scene.attrs.get('dataset')} store, --store is {dataset}")


def check_inputs(methods, store: Path, prior_store: Path | None, raw: Path | None) -> None:
    """Every input agrees with the store before the first cell: a learned model was trained on the store's dataset
    (its inputs are normalised with that dataset's statistics), a constant-velocity prior comes from the same
    dataset, and raw scans (KISS-ICP on raw data) exist only for KITTI stores."""
    from admbench.benchmark.learned import AdmFusion
    from admbench.checkpoints.files import load_checkpoint
    from admbench.store import open_store

    dataset = open_store(store, verify=False).attrs.get("dataset")
    if prior_store is not None:
        theirs = open_store(prior_store, verify=False).attrs.get("dataset")
        if theirs != dataset:
            raise ConfigError(f"--prior-store {prior_store}: a {theirs} store, --store {store} is {dataset}: a mean "
                              "motion of another dataset is no prior for it")
    if raw is not None and dataset != "kitti":
        raise ConfigError(f"--raw {raw}: KISS-ICP on raw scans is wired for KITTI stores, --store {store} is "
                          f"{dataset}")
    for m in methods:
        if not isinstance(m, AdmFusion):
            continue
        for replicate, path in m.checkpoints.items():
            trained = ((load_checkpoint(path).get("inputs") or {}).get("statistics") or {}).get("dataset")
            if trained is not None and trained != dataset:
                raise ConfigError(f"--runs: {path} ({m.label}, {replicate}) was trained on {trained} data, --store "
                                  f"{store} is {dataset}: its inputs would be normalised with another dataset's "
                                  "statistics")


def run_robustness(opts: Options, say: Callable[[str], None] = print) -> dict[str, Any]:
    """Run (or resume) the benchmark into ``opts.out``; returns the report written to robustness.json."""
    from admbench.preprocess.engine import check_engine

    t0 = time.perf_counter()
    check_engine(opts.engine, opts.dask_address)
    names = conditions.parse_conditions(",".join(opts.condition_names or []), opts.scenes)
    severities = conditions.parse_severities(",".join(opts.severities))
    sequences = _sequences(opts.store, opts.sequences)
    scenes = {n: Path(p) for n, p in opts.scenes.items()}
    _check_scenes(scenes, opts.store, sequences)
    if opts.prior_store is not None and not Path(opts.prior_store).exists():
        raise AdmbenchError(f"--prior-store {opts.prior_store}: no such store")
    from admbench.benchmark.external import parse_predictions
    from admbench.device import resolve_device

    inputs = Inputs(Path(opts.store), sequences, [Path(r) for r in opts.runs], opts.raw, opts.seeds,
                    opts.prior_store, say, parse_predictions(opts.predictions))
    wanted = opts.methods
    if wanted and inputs.predictions and "predictions" not in wanted:
        wanted = [*wanted, "predictions"]      # --predictions asks for its rows
    methods = build_methods(inputs, wanted)
    device = str(resolve_device(opts.device, option="--device"))
    check_inputs(methods, Path(opts.store), opts.prior_store, opts.raw)
    keys = [m.key for m in methods]
    reference = opts.reference or ("kiss-icp" if "kiss-icp" in keys else None)
    if reference is not None and reference not in keys:
        raise ConfigError(f"--reference {reference!r}: not one of the methods ({', '.join(keys)})")
    out = Path(opts.out)
    lock = output.prepare(out, [opts.store, opts.raw, opts.prior_store, *opts.runs, *scenes.values(),
                                *(folder for _, _, folder in inputs.predictions)],
                          overwrite=opts.overwrite)
    try:
        plan = plan_cells(methods, names, severities, opts.seeds_of_conditions)
        say(f"{len(methods)} method(s) × {len(names)} condition(s) × {', '.join(severities)} on "
            f"{', '.join(sequences)}: {len(plan.cells)} cell(s) into {out}")
        job = Job(Path(opts.store), sequences, conditions.CLEAN, "-", int(opts.condition_seed), device)
        records = execute(plan, job, out, opts.workers, say, scenes=scenes, engine=opts.engine,
                          dask_address=opts.dask_address)
        report = build_report(methods, plan, records, names, severities, reference, opts, sequences)
        report["scenes"] = {n: str(p) for n, p in scenes.items()}
        report["device"] = device
        report["wall_seconds"] = time.perf_counter() - t0
        report["cell_seconds"] = float(sum(r["seconds"] for r in records))   # every cell's own time, kept ones too
        paths = render.write_all(report, out)
        say(f"tables: {paths['md']}, {paths['tex']}, {paths['csv']}, {paths['json']}; heatmap {paths['png']} "
            f"({report['wall_seconds']:.0f} s)")
    finally:
        lock.release()
    return report


def build_report(methods, plan, records, names, severities, reference, opts: Options, sequences) -> dict[str, Any]:
    table = summary.cell_table(records)
    unaffected = set(plan.unaffected)
    clean_only = {m.key for m in methods if m.clean_only}
    summaries = {}
    for metric in summary.METRICS:
        values = {m.key: {k: (v[metric]["mean"]) for k, v in table.get(m.key, {}).items()} for m in methods}
        summaries[metric] = summary.summarise(values, names, severities, reference, unaffected, clean_only)
    status = {m.key: {c: plan.unaffected[(m.key, c)] for c in names if (m.key, c) in plan.unaffected}
              for m in methods}
    return {"admbench_benchmark": FORMAT, "benchmark": "robustness", "store": str(opts.store),
            "sequences": sequences, "conditions": names, "severities": severities,
            "levels": {c: conditions.get(c).levels for c in names},
            "condition_seed": opts.seeds_of_conditions[0], "condition_seeds": opts.seeds_of_conditions,
            "reference": reference, "methods": [m.key for m in methods],
            "labels": {m.key: m.label for m in methods}, "sensors": {m.key: list(m.sensors) for m in methods},
            "replicates": {m.key: list(m.replicates) for m in methods}, "learned": {m.key: m.learned for m in methods},
            "notes": {m.key: m.note for m in methods}, "status": status,
            "cells": {m: {f"{c}/{s}": v for (c, s), v in cells.items()} for m, cells in table.items()},
            "summary": summaries,
            "metrics": {"t_rel": "KITTI devkit t_rel (%), segments pooled over sequences",
                        "ate": "ATE RMSE after SE(3) alignment (m), pooled over frames"}}
