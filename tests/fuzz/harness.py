"""Run admbench on mutated inputs and classify each outcome.

Every input runs the CLI's `main()` in a forked child (no interpreter start-up, but a crash, a
hang or a leaked global cannot touch the next input) on a fresh copy of its kind's clean
workspace. Outcomes:

- ``clean``: exit 0 and the kind's damage check finds nothing wrong;
- ``clear_error``: exit 2, the last stderr line is the only ``error:`` line and names the file;
- ``unclear_error``: any other refusal (another exit code, a message not naming the file);
- ``traceback``: an exception escaped `main`, or a hang past the time limit;
- ``silent_damage``: exit 0 with a result the damage check rejects.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import random
import select
import shutil
import signal
import sys
import tempfile
import time
import traceback
import warnings
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from tests.fuzz.kinds import KINDS, FileKind, build_base
from tests.fuzz.mutations import GENERIC, MUTATIONS

OUTCOMES = ("clean", "clear_error", "unclear_error", "traceback", "silent_damage")
BAD = ("unclear_error", "traceback", "silent_damage")


@dataclass
class Outcome:
    kind: str
    mutation: str
    seed: int
    outcome: str
    detail: str = ""
    seconds: float = 0.0


@dataclass
class Report:
    counts: dict[str, Counter] = field(default_factory=dict)
    failures: list[Outcome] = field(default_factory=list)
    seconds: float = 0.0

    def add(self, result: Outcome) -> None:
        self.counts.setdefault(result.kind, Counter())[result.outcome] += 1
        if result.outcome in BAD:
            self.failures.append(result)

    @property
    def inputs(self) -> int:
        return sum(sum(c.values()) for c in self.counts.values())

    def table(self) -> str:
        head = f"{'file kind':<18} {'inputs':>6} " + " ".join(f"{o:>13}" for o in OUTCOMES)
        lines = [head, "-" * len(head)]
        total = Counter()
        for kind in sorted(self.counts):
            c = self.counts[kind]
            total.update(c)
            lines.append(f"{kind:<18} {sum(c.values()):>6} " + " ".join(f"{c[o]:>13}" for o in OUTCOMES))
        lines.append("-" * len(head))
        lines.append(f"{'all':<18} {sum(total.values()):>6} " + " ".join(f"{total[o]:>13}" for o in OUTCOMES))
        return "\n".join(lines)


class Fuzzer:
    """Clean workspaces built once under ``root``; `run` tries one (kind, mutation, seed) input."""

    def __init__(self, root: Path, time_limit: float = 120.0, keep: Path | None = None):
        self.root, self.time_limit, self.keep = Path(root), time_limit, keep
        self._bases: dict[str, Path] = {}

    def base(self, name: str) -> Path:
        if name not in self._bases:
            with _quiet():
                self._bases[name] = build_base(name, self.root / "bases")
        return self._bases[name]

    def run(self, kind: FileKind, mutation: str, seed: int) -> Outcome:
        base = self.base(kind.base)
        t0 = time.perf_counter()
        work = Path(tempfile.mkdtemp(prefix=f"{kind.name}-", dir=self.root))
        try:
            ws = work / "ws"
            shutil.copytree(base, ws, symlinks=True)
            if kind.setup is not None:
                kind.setup(ws)
            target = kind.target_path(ws)
            data = target.read_bytes()
            target.unlink()  # the copy may be a link into the base: never write through it
            target.write_bytes(MUTATIONS[mutation](data, random.Random(seed), kind.binary))
            outcome, detail = _in_child(lambda: _classify(kind, ws), self.time_limit)
            if outcome in BAD and self.keep is not None:
                dest = self.keep / f"{kind.name}-{mutation}-{seed}"
                shutil.copytree(ws, dest, symlinks=True, dirs_exist_ok=True)
        finally:
            shutil.rmtree(work, ignore_errors=True)
        return Outcome(kind.name, mutation, seed, outcome, detail, time.perf_counter() - t0)


def _classify(kind: FileKind, ws: Path) -> tuple[str, str]:
    from admbench.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            code = main(kind.argv(ws))
    except BaseException:  # noqa: BLE001 - exactly what the fuzzer looks for
        frame = traceback.extract_tb(sys.exc_info()[2])[-1]
        where = f"{Path(frame.filename).name}:{frame.lineno}"
        return "traceback", f"{where}: {traceback.format_exc().strip().splitlines()[-1][:300]}"
    text = err.getvalue()
    if "Traceback (most recent call last)" in text:
        return "traceback", text.strip().splitlines()[-1][:300]
    lines = [line for line in text.strip().splitlines() if line.strip()]
    if code == 0:
        try:
            problem = kind.damage(ws)
        except Exception as exc:  # noqa: BLE001 - a result the check cannot even read is damaged
            problem = f"result unreadable: {type(exc).__name__}: {str(exc)[:200]}"
        return ("silent_damage", problem) if problem else ("clean", "")
    last = lines[-1] if lines else ""
    errors = [line for line in lines if line.startswith("error:")]
    if code == 2 and errors == [last] and any(name in last for name in kind.error_names()):
        return "clear_error", last[:300]
    return "unclear_error", f"exit {code}: {' | '.join(lines[-3:])[:300]}"


def _in_child(fn, time_limit: float) -> tuple[str, str]:
    """Run ``fn`` in a forked child; its (outcome, detail) comes back through a pipe."""
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # child
        os.close(read_fd)
        try:
            import torch

            torch.set_num_threads(1)
            result = fn()
        except BaseException as exc:  # noqa: BLE001
            result = ("traceback", f"harness: {type(exc).__name__}: {exc}")
        with os.fdopen(write_fd, "w") as pipe:
            pipe.write(json.dumps(result))
        os._exit(0)
    os.close(write_fd)
    with os.fdopen(read_fd) as pipe:
        ready, _, _ = select.select([pipe], [], [], time_limit)
        if not ready:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return "traceback", f"hang: no result after {time_limit:.0f} s"
        text = pipe.read()  # the child writes its result in one go, then exits
    _, status = os.waitpid(pid, 0)
    if not text:
        return "traceback", f"child died (wait status {status})"
    outcome, detail = json.loads(text)
    return outcome, detail


@contextlib.contextmanager
def _quiet():
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def plan(seed: int, per_kind: int, kinds: list[str] | None = None,
         every_mutation: bool = False) -> list[tuple[str, str, int]]:
    """``per_kind`` inputs of each kind, cycling through the kind's mutations (offset per kind), seeds from
    ``seed``; ``every_mutation`` adds one input for each format-specific (not `GENERIC`) mutation of a kind
    that the cycle left out."""
    names = kinds or list(KINDS)
    out = []
    for ki, kind in enumerate(names):
        muts = list(KINDS[kind].mutations)
        for i in range(per_kind):
            out.append((kind, muts[(ki + seed + i) % len(muts)], seed * 100003 + ki * 1009 + i))
        if every_mutation:
            tried = {m for k, m, _ in out if k == kind}
            for j, mutation in enumerate(m for m in muts if m not in tried and m not in GENERIC):
                out.append((kind, mutation, seed * 100003 + ki * 1009 + per_kind + j))
    return out
