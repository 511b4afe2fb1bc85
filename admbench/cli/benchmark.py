"""`admbench benchmark robustness`: every method under every sensor degradation, one table; `benchmark export`:
the same conditions as KITTI datasets for methods outside admbench (docs/benchmark.md)."""

from __future__ import annotations

from pathlib import Path

import typer

from admbench.cli.vocabulary import (
    comma_list,
    seq_alias,
    sequence_alias,
    sequences_option,
    wanted_sequences,
)


def robustness_command(
    store: Path = typer.Option(..., "--store", help="Store to benchmark (its LiDAR vertex images are what every "
                               "LiDAR method registers)."),
    out: Path = typer.Option(..., "--out", "-o", help="Output folder: robustness.md/.tex/.csv/.json, a heatmap, "
                             "cells/ (one file per finished cell; a rerun keeps them)."),
    runs: list[str] | None = typer.Option(None, "--runs", help="Training runs or seed sets, comma list; runs "
                                             "whose configs differ only in the seed are one method."),
    raw: Path | None = typer.Option(None, "--raw", help="Raw KITTI odometry 'dataset' folder of the store: adds "
                                       "KISS-ICP's clean row on the raw scans."),
    seeds: str | None = typer.Option(None, "--seeds", help="Training seeds of the learned methods to use, e.g. "
                                        "0,1,2 (default: every finished seed)."),
    sequences: list[str] | None = sequences_option("Sequences to score, comma list (default: all)."),
    seq: list[str] | None = seq_alias(),
    sequence: list[str] | None = sequence_alias(),
    severities: str = typer.Option("moderate", "--severities", help="Comma list of light, moderate, heavy."),
    condition_list: list[str] | None = typer.Option(None, "--conditions", help="Conditions, comma list "
                                                       "of names or SENSOR=KIND faults (default: all; clean is "
                                                       "always included)."),
    methods: list[str] | None = typer.Option(None, "--methods", help="Methods, comma list of adm-fusion, "
                                                "kiss-icp, kiss-icp-raw, constant-velocity, zero-motion "
                                                "(default: all that the inputs allow)."),
    reference: str | None = typer.Option(None, "--reference", help="Method the corruption error is relative "
                                            "to (default: kiss-icp)."),
    prior_store: Path | None = typer.Option(None, "--prior-store", help="Store whose training ground truth "
                                               "gives the constant-velocity step (default: the benchmarked "
                                               "store itself, marked as an oracle prior)."),
    scene: list[str] | None = typer.Option(None, "--scene", help="A scene condition's store, NAME=STORE "
                                              "(repeatable), e.g. tunnel=tunnel_test.zarr: the same sequences "
                                              "driven through another world (admbench synth kitti --scene tunnel)."),
    condition_seed: int = typer.Option(0, "--condition-seed", help="Seed of every condition's random draws."),
    condition_seeds: str | None = typer.Option(None, "--condition-seeds", help="Several condition seeds, e.g. 0-4 "
                                                  "or 0,1,2: every degraded cell once per seed (noise, dropped "
                                                  "points, outage placement drawn anew); the tables' ± and n are "
                                                  "over training seeds × condition seeds."),
    workers: int = typer.Option(1, "--workers", "-j", help="Cells computed in parallel processes (local engine; "
                                "Dask: size of the local cluster started)."),
    engine: str = typer.Option("local", "--engine", help="local: forked processes on this machine; dask: tasks of "
                               "a Dask cluster (--dask-address, else a LocalCluster of --workers processes)."),
    dask_address: str | None = typer.Option(None, "--dask-address", help="Scheduler of a running Dask cluster, "
                                               "tcp://HOST:PORT (workers need the stores, runs and OUT at the same "
                                               "paths)."),
    device: str = typer.Option("auto", "--device", help="Device of the learned models: auto (a GPU if torch "
                               "sees one), cpu, cuda, cuda:N; a learned cell's fingerprint holds it, so a cell "
                               "computed on another device is computed again."),
    predictions: list[str] | None = typer.Option(None, "--predictions", help="A method run outside admbench on "
                                                    "`benchmark export`'s folders, NAME:SENSORS=DIR (repeatable; "
                                                    "SENSORS a set, LO ... RLVIO, or names joined by +): DIR/clean/"
                                                    "SEQ.txt and DIR/CONDITION/SEVERITY/csN/SEQ.txt, KITTI poses."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Print only the summary line, not each cell."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Empty OUT first (only an admbench benchmark "
                                   "folder); without it a rerun resumes."),
) -> None:
    """Run every method under every degradation on the same frames: t_rel, ATE*, mRR, mCE, router weights."""
    from admbench.benchmark.robustness import Options, run_robustness
    from admbench.degrade.conditions import parse_scenes
    from admbench.seed_sets import parse_seeds

    opts = Options(store=store, out=out, runs=[Path(r) for r in comma_list(runs)], raw=raw,
                   sequences=wanted_sequences(sequences, seq, sequence),
                   seeds=parse_seeds(seeds) if seeds else None, condition_names=comma_list(condition_list) or None,
                   severities=comma_list(severities) or ["moderate"], methods=comma_list(methods) or None,
                   reference=reference, prior_store=prior_store, condition_seed=condition_seed,
                   condition_seeds=parse_seeds(condition_seeds, "--condition-seeds") if condition_seeds else None,
                   workers=workers,
                   engine=engine, dask_address=dask_address, device=device, overwrite=overwrite,
                   scenes={n: Path(p) for n, p in parse_scenes(scene).items()}, predictions=list(predictions or []))
    if opts.runs == [] and opts.methods and "adm-fusion" in opts.methods:
        from admbench.errors import ConfigError

        raise ConfigError("--methods adm-fusion needs --runs")
    run_robustness(opts, say=_quiet_say if quiet else typer.echo)


def _quiet_say(line: str) -> None:
    """`-q`: the per-cell lines are left out, the closing line (the tables written) is kept."""
    if line.startswith("tables: "):
        typer.echo(line)


def export_command(
    store: Path = typer.Option(..., "--store", help="Store whose frames are exported (as the benchmark's "
                               "built-in methods see them under each condition)."),
    out: Path = typer.Option(..., "--out", "-o", help="Output folder: one KITTI odometry dataset (and raw drives) "
                             "per condition, severity and condition seed, and export.json (written last)."),
    sequences: list[str] | None = sequences_option("Sequences to export, comma list (default: all)."),
    seq: list[str] | None = seq_alias(),
    sequence: list[str] | None = sequence_alias(),
    severities: str = typer.Option("moderate", "--severities", help="Comma list of light, moderate, heavy."),
    condition_list: list[str] | None = typer.Option(None, "--conditions", help="Conditions, comma list of names "
                                                       "or SENSOR=KIND faults (default: all; clean is always "
                                                       "included)."),
    condition_seeds: str = typer.Option("0", "--condition-seeds", help="Condition seeds, e.g. 0-4 or 0,1,2: one "
                                        "folder per seed (the draws as in `benchmark robustness`)."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace a finished export in OUT (only an "
                                   "admbench export folder)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Print only the closing line."),
) -> None:
    """Write each condition's frames as a KITTI odometry dataset (velodyne .bin, image_2, times, calib, IMU,
    poses) with its KITTI raw drives (frame stamps, the IMU as OXTS packets, raw calib, mapping.txt) for methods
    outside admbench; score their trajectories with `robustness --predictions`."""
    from admbench.benchmark.export import ExportOptions, export_conditions
    from admbench.seed_sets import parse_seeds

    opts = ExportOptions(store=store, out=out, sequences=wanted_sequences(sequences, seq, sequence),
                         condition_names=comma_list(condition_list) or None,
                         severities=comma_list(severities) or ["moderate"],
                         condition_seeds=parse_seeds(condition_seeds, "--condition-seeds"), overwrite=overwrite)
    export_conditions(opts, say=(lambda line: typer.echo(line) if " folder(s) into " in line else None)
                      if quiet else typer.echo)


def register(app: typer.Typer) -> None:
    bench = typer.Typer(help="Benchmarks over several methods: robustness to sensor degradations.",
                        no_args_is_help=True)
    bench.command("robustness")(robustness_command)
    bench.command("export")(export_command)
    app.add_typer(bench, name="benchmark")
