"""`admbench experiment`: controlled experiments on a store (does routing follow degradation? how does drift fall
with the training budget?)."""

from __future__ import annotations

from pathlib import Path

import typer

from admbench.cli.vocabulary import (
    RENAMED_OUT,
    Renamed,
    out_option,
    positional_out,
    quiet_option,
    renamed_command,
)

#: `--span` is the older spelling of `--degrade-span` (as `predict` spells it).
RENAMED_SPAN = Renamed("span", "degrade_span", "--degrade-span", "--span {value}")

experiment_app = typer.Typer(help="Controlled experiments on a store.", no_args_is_help=True)


def _split_default(option: str, stores: list[Path], split: str, *values: list[str] | None) -> list[str]:
    """The sequences given under ``option``, else those the stores mark ``split`` (as the readers write it)."""
    from admbench.cli.vocabulary import parse_sequences

    if parse_sequences(*values):
        return _names(option, *values)
    from admbench.store.splits import split_sequences

    existing = [p for p in stores if Path(p).exists()]
    found = split_sequences(existing, split) if existing else None
    if not found:
        from admbench.errors import ConfigError

        where = ", ".join(map(str, stores))
        raise ConfigError(f"{option}: give at least one sequence name (comma list, e.g. 00,01,02); {where} marks "
                          f"no sequence as {split}")
    return found


def _names(option: str, *values: list[str] | None) -> list[str]:
    """The sequences of a split given under its name or its older spelling; none at all is one error naming it."""
    from admbench.cli.vocabulary import parse_sequences

    names = parse_sequences(*values)
    if not names:
        from admbench.errors import ConfigError

        raise ConfigError(f"{option}: give at least one sequence name (comma list, e.g. 00,01,02)")
    return names


@experiment_app.command("routing", cls=renamed_command(RENAMED_OUT, RENAMED_SPAN))
def routing_command(
    store: Path = typer.Argument(..., help="Store holding the training (and, without --test-store, held-out) "
                                 "sequences."),
    legacy_out: Path | None = positional_out(),
    out: Path = out_option("Output folder: runs/, predictions/, routing.json, routing_fig5.png."),
    train_sequences: list[str] | None = typer.Option(None, "--train-sequences", help="Training sequences, "
                                                        "comma list (default: the store's train split)."),
    test_sequences: list[str] | None = typer.Option(None, "--test-sequences", help="Held-out sequences, comma "
                                                       "list (default: the test split of --test-store, else of "
                                                       "STORE)."),
    train: list[str] | None = typer.Option(None, "--train", hidden=True, help="Older spelling of "
                                              "--train-sequences."),
    test: list[str] | None = typer.Option(None, "--test", hidden=True, help="Older spelling of --test-sequences."),
    degrade: str = typer.Option("imu=noise:2", "--degrade", help="SENSOR=KIND[:LEVEL] (admbench.degrade.window)."),
    prob: float = typer.Option(0.5, "--prob", help="Fraction of training windows that get the degradation."),
    epochs: int = typer.Option(4, "--epochs", help="Epochs of each of the two models."),
    degrade_span: int = typer.Option(20, "--degrade-span", help="Test time: degrade every other span of this many "
                                     "frames."),
    span: int | None = typer.Option(None, "--span", hidden=True, help="Older spelling of --degrade-span."),
    sensors: str = typer.Option("LVIO", "--sensors", help="Sensor set of both models: LO, VO, LIO, VIO, "
                                 "LVIO or RLVIO."),
    config: str = typer.Option("tiny", "--config", help="Bundled config name or YAML path."),
    seed: int = typer.Option(0, "--seed", help="Training seed of both models (one experiment)."),
    seeds: str | None = typer.Option(None, "--seeds", help="Several training seeds, e.g. 0,1,2: one experiment "
                                        "per seed in OUT/seed-N and their spread in OUT/routing_seeds.json."),
    set_: list[str] = typer.Option([], "--set", help="Config override for both models: section.key=value."),
    init_from: Path | None = typer.Option(None, "--init-from", help="Initialise both models from this run."),
    clean_run: Path | None = typer.Option(None, "--clean-run",
                                             help="Use this trained run as the clean-trained model."),
    test_store: Path | None = typer.Option(None, "--test-store",
                                              help="Store of the held-out sequences (default: STORE)."),
    quiet: bool = quiet_option("No progress lines (training, prediction); the results are still printed."),
    device: str = typer.Option("auto", "--device", help="Device of both models' training and prediction: auto "
                               "(a GPU if torch sees one), cpu, cuda, cuda:N."),
) -> None:
    """Train with a degradation on a fraction of windows (and a clean twin); report router weights and drift."""
    from admbench.cli.vocabulary import legacy_notice
    from admbench.degrade.window import Degradation
    from admbench.experiments.routing import RoutingSetup, run_routing_experiment

    for old, new, given in (("--train", "--train-sequences", train), ("--test", "--test-sequences", test)):
        if given:
            legacy_notice(old, new)
    train_names = _split_default("--train-sequences", [store], "train", train_sequences, train)
    test_names = _split_default("--test-sequences", [test_store or store], "test", test_sequences, test)
    Degradation.parse(degrade)   # a bad spec fails before any training
    if not 0.0 < prob <= 1.0:
        from admbench.errors import ConfigError

        raise ConfigError(f"--prob must be in (0, 1], got {prob}")
    setup = RoutingSetup(config=config, sensors=sensors, degrade=degrade, degrade_prob=prob, epochs=epochs,
                         span=degrade_span, seed=seed, overrides=tuple(set_))
    common = dict(train_sequences=train_names, test_sequences=test_names, setup=setup, init_from=init_from,
                  clean_run=clean_run, test_store=test_store, device=device,
                  log=(lambda line: None) if quiet else typer.echo)
    if seeds is not None:
        from admbench.experiments.routing_seeds import RESULT_FILE, report_lines, run_routing_seeds
        from admbench.seed_sets import parse_seeds

        result = run_routing_seeds(store, out, parse_seeds(seeds), **common)
        for line in report_lines(result):
            typer.echo(line)
        typer.echo(f"results: {out / RESULT_FILE} (each seed: {out}/seed-N/routing.json)")
        return
    result = run_routing_experiment(store, out, **common)
    if quiet:   # the report the progress lines end with
        from admbench.experiments.routing import report_lines

        for line in report_lines(result):
            typer.echo(line)
    typer.echo(f"results: {out / 'routing.json'}   plot: {result['plot']}")


@experiment_app.command("learning-curve")
def learning_curve_command(
    store: Path = typer.Argument(..., help="Training store (validation: held in, the tail of each drive)."),
    test_store: Path = typer.Argument(..., help="Store of the held-out sequences."),
    out: Path = out_option("Output folder: runs/, predictions/, learning_curve.json and learning_curve.png."),
    test_sequences: list[str] | None = typer.Option(None, "--test-sequences", help="Held-out sequences, comma "
                                                       "list (required)."),
    train_sequences: list[str] | None = typer.Option(None, "--train-sequences", help="Training sequences, "
                                                        "comma list (default: the store's train split, or all)."),
    budgets: str = typer.Option("1,2,4", "--budgets", help="Training budgets in epochs, comma list (log-spaced "
                                "is best, e.g. 1,2,4,8)."),
    seeds: str = typer.Option("0", "--seeds", help="Training seeds, e.g. 0,1,2 or 0-2."),
    config: str = typer.Option("tiny", "--config", help="Bundled config name or YAML path."),
    set_: list[str] = typer.Option([], "--set", help="Config override of every run: section.key=value."),
    init_from: Path | None = typer.Option(None, "--init-from", help="Initialise every run from this run."),
    reference: list[str] = typer.Option([], "--reference", help="NAME=PREDICTIONS: another method's prediction "
                                        "folder of the same held-out drives (e.g. KISS-ICP's), drawn as a line."),
    quiet: bool = quiet_option("No progress lines (each run trained and scored); the results line is still "
                               "printed."),
    device: str = typer.Option("auto", "--device", help="Device of every run's training: auto (a GPU if torch "
                               "sees one), cpu, cuda, cuda:N (sets train.device)."),
) -> None:
    """Train the same recipe at several budgets and seeds; plot held-out t_rel / r_rel against samples and time,
    with the gyro's rotation floor (ground-truth translation) and any --reference drawn as lines."""
    from admbench.errors import ConfigError
    from admbench.experiments.learning_curve import CurveSetup, reference_scores, run_learning_curve
    from admbench.seed_sets import parse_seeds

    try:
        budget_list = tuple(int(b) for b in budgets.split(",") if b.strip())
    except ValueError:
        raise ConfigError(f"--budgets: a comma list of epoch counts, got {budgets!r}") from None
    tests = _names("--test-sequences", test_sequences)
    from admbench.cli.vocabulary import parse_sequences

    trains = parse_sequences(train_sequences) or None
    setup = CurveSetup(config=config, overrides=(*set_, f"train.device={device}"), budgets=budget_list,
                       seeds=tuple(parse_seeds(seeds)),
                       init_from=str(init_from) if init_from else None,
                       train_sequences=tuple(trains) if trains else None, test_sequences=tuple(tests),
                       references=reference_scores(reference, tests))
    result = run_learning_curve(store, test_store, out, setup, log=(lambda line: None) if quiet else typer.echo)
    typer.echo(f"results: {out / 'learning_curve.json'}   plot: {result['plot']}")


def register(app: typer.Typer) -> None:
    app.add_typer(experiment_app, name="experiment")
