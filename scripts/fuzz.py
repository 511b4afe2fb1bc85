"""Fuzz every input admbench reads for a time budget; print per file kind what happened.

    python scripts/fuzz.py --budget 600 [--seed 1] [--kinds poses,checkpoint] [--keep failures/]

Each round tries one new seeded mutation of every kind, cycling through the mutations that apply to
it (see tests/fuzz/kinds.py for the kinds, their mutations and how each judges a result damaged). Exit status 1
when any input ended in a traceback, silent damage or an unclear error; --keep saves those workspaces to reproduce
them.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.fuzz.harness import Fuzzer, Report, plan  # noqa: E402
from tests.fuzz.kinds import KINDS  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=float, required=True, help="Seconds to spend (workspace set-up included).")
    parser.add_argument("--seed", type=int, default=1, help="First seed; the same seed tries the same inputs.")
    parser.add_argument("--kinds", default=None, help=f"Comma list (default: all of {', '.join(KINDS)}).")
    parser.add_argument("--keep", type=Path, default=None, help="Folder to save failing workspaces into.")
    parser.add_argument("--time-limit", type=float, default=120.0, help="Seconds one input may run (a hang).")
    args = parser.parse_args(argv)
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
                    print(f"{result.outcome}: {kind} {mutation} seed {seed}: {result.detail}", flush=True)
            round_no += 1
    report.seconds = time.perf_counter() - t0
    print(report.table())
    print(f"{report.inputs} inputs in {report.seconds:.0f} s (seed {args.seed}, {round_no} rounds)")
    return 1 if report.failures else 0


if __name__ == "__main__":
    sys.exit(main())
