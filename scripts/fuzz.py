"""Fuzz every input admbench reads for a time budget; print per file kind what happened.

    python scripts/fuzz.py --budget 600 [--seed 1] [--kinds poses,checkpoint] [--keep failures/]
    python scripts/fuzz.py --case mcap:zstd_bomb:25231 [--keep failures/]     # one input again

Each round tries one new seeded mutation or scenario of every kind, cycling through those that apply to
it (see tests/fuzz/kinds.py for the kinds, their mutations and how each judges a result damaged, and
tests/fuzz/scenarios.py for the links, outputs, names and environments a scenario changes). Exit status 1
when any input ended in a traceback, silent damage, an unclear error or an unsafe write; each such input
is printed with the --case line that tries it again, and --keep saves its workspace (and the outside
folder beside it) to look at.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.fuzz.harness import ALL, Fuzzer, Report, plan  # noqa: E402
from tests.fuzz.kinds import KINDS  # noqa: E402


def _one(parser: argparse.ArgumentParser, args) -> int:
    """Try the input ``--case KIND:MUTATION:SEED``; print its outcome; exit 1 unless clean or a clear error."""
    kind, _, rest = args.case.partition(":")
    mutation, _, seed = rest.partition(":")
    if kind not in KINDS or mutation not in KINDS[kind].mutations or not seed.lstrip("-").isdigit():
        parser.error(f"--case {args.case!r}: not KIND:MUTATION:SEED of a kind and one of its mutations "
                     f"(kinds: {', '.join(KINDS)}; mutations: {', '.join(ALL)})")
    with tempfile.TemporaryDirectory(prefix="admbench-fuzz-") as tmp:
        result = Fuzzer(Path(tmp), time_limit=args.time_limit, keep=args.keep).run(KINDS[kind], mutation, int(seed))
    print(f"{result.outcome}: {kind} {mutation} seed {seed} ({result.seconds:.1f} s){': ' if result.detail else ''}"
          f"{result.detail}")
    if args.keep is not None and result.outcome not in ("clean", "clear_error"):
        print(f"workspace kept in {args.keep / f'{kind}-{mutation}-{seed}'}")
    return 0 if result.outcome in ("clean", "clear_error") else 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=float, default=None, help="Seconds to spend (workspace set-up included).")
    parser.add_argument("--seed", type=int, default=1, help="First seed; the same seed tries the same inputs.")
    parser.add_argument("--kinds", default=None, help=f"Comma list (default: all of {', '.join(KINDS)}).")
    parser.add_argument("--keep", type=Path, default=None, help="Folder to save failing workspaces into.")
    parser.add_argument("--time-limit", type=float, default=120.0, help="Seconds one input may run (a hang).")
    parser.add_argument("--case", default=None, metavar="KIND:MUTATION:SEED",
                        help="Try this one input (as printed for a failure) instead of fuzzing for --budget.")
    args = parser.parse_args(argv)
    if args.case is not None:
        return _one(parser, args)
    if args.budget is None:
        parser.error("give --budget SECONDS (or --case KIND:MUTATION:SEED)")
    kinds = args.kinds.split(",") if args.kinds else list(KINDS)
    unknown = set(kinds) - set(KINDS)
    if unknown:
        parser.error(f"unknown kind(s) {', '.join(sorted(unknown))}")
    t0 = time.perf_counter()
    report = Report()
    with tempfile.TemporaryDirectory(prefix="admbench-fuzz-") as tmp:
        fuzzer = Fuzzer(Path(tmp), time_limit=args.time_limit, keep=args.keep)
        round_no = 0
        while time.perf_counter() - t0 < args.budget:
            for kind, mutation, seed in plan(args.seed + round_no, 1, kinds):
                if time.perf_counter() - t0 >= args.budget:
                    break
                result = fuzzer.run(KINDS[kind], mutation, seed)
                report.add(result)
                if result.outcome not in ("clean", "clear_error"):
                    print(f"{result.outcome}: {kind} {mutation} seed {seed}: {result.detail}\n"
                          f"    again: python scripts/fuzz.py --case {kind}:{mutation}:{seed}", flush=True)
            round_no += 1
    report.seconds = time.perf_counter() - t0
    print(report.table())
    print(f"{report.inputs} inputs in {report.seconds:.0f} s (seed {args.seed}, {round_no} rounds)")
    return 1 if report.failures else 0


if __name__ == "__main__":
    sys.exit(main())
