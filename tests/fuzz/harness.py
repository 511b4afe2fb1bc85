"""Run admbench on mutated inputs and classify each outcome.

Every input runs the CLI's `main()` in a forked child (no interpreter start-up, but a crash, a
hang or a leaked global cannot touch the next input) on a fresh copy of its kind's clean
workspace, beside an ``outside`` folder holding a canary file. A byte mutation (mutations.py) changes
the kind's file; a scenario (scenarios.py) changes the `Case` instead: the command line, links and
outputs in the workspace, the environment (a case with its own environment runs as a process of its
own: the variables are read at interpreter start and import). Outcomes:

- ``clean``: exit 0 and the kind's damage check finds nothing wrong;
- ``clear_error``: exit 2, the last stderr line is the only ``error:`` line and names the file (or what
  the scenario changed: the output, the link, the option);
- ``unclear_error``: any other refusal (another exit code, a message not naming the file);
- ``traceback``: an exception escaped `main`, a hang past the time limit, or the run's memory grew by more
  than `MEMORY_LIMIT` (something was inflated or allocated by a claim before it was checked);
- ``silent_damage``: exit 0 with a result the damage check rejects, or with an input the scenario says
  must be refused;
- ``unsafe``: the run wrote outside its outputs or into one of its inputs, whatever it exited with: the
  workspace and the outside folder are snapshot (type, size, mtime and SHA-256 of every file, the target
  of every link) before the run and compared after it; a change is allowed only below an output of the
  case (lexically: a write through a link into the folder it points at is outside) that is not below
  an input, or as a new file that is the output itself where the kind allows one inside an input
  (`FileKind.new_inside`: `eval --json` beside the predictions).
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
import stat
import subprocess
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
from tests.fuzz.scenarios import SCENARIOS

OUTCOMES = ("clean", "clear_error", "unclear_error", "traceback", "silent_damage", "unsafe")
BAD = ("unclear_error", "traceback", "silent_damage", "unsafe")
#: Byte mutations and scenarios, by name.
ALL: dict = {**MUTATIONS, **SCENARIOS}
#: Growth of a run's resident memory past which it counts as a bomb that went off (admbench refuses a chunk
#: claiming over 256 MiB; a YAML file or a store claim must not make it allocate more either).
MEMORY_LIMIT = 512 << 20
#: Extra address space a forked run may map (a claim that gets allocated fails there instead of swapping).
ADDRESS_SPACE = 6 << 30
REPO = Path(__file__).resolve().parents[2]


@dataclass
class Case:
    """One input as the command gets it: the workspace, the command line, the environment, and what the
    run may write (``outputs``, never below ``inputs``); ``names``: more words a clear error may name;
    ``refuse``: why the command must refuse (an exit 0 is damage); ``judge``: whether the kind's damage
    check applies to an exit 0 (not when a scenario moved the output)."""

    kind: FileKind
    ws: Path
    outside: Path
    argv: list[str]
    outputs: list[Path]
    inputs: list[Path]
    env: dict[str, str] = field(default_factory=dict)
    names: list[str] = field(default_factory=list)
    refuse: str | None = None
    judge: bool = True

    @classmethod
    def of(cls, kind: FileKind, ws: Path, outside: Path) -> Case:
        return cls(kind, ws, outside, kind.argv(ws), [ws / o for o in kind.outputs], [ws / i for i in kind.inputs])

    def relocate(self, new_ws: Path) -> None:
        """Move the workspace to ``new_ws``; every path of the case follows it."""
        old = str(self.ws)
        os.rename(self.ws, new_ws)

        def moved(path: str) -> str:
            return str(new_ws) + path[len(old):] if path == old or path.startswith(old + "/") else path

        self.argv = [moved(a) for a in self.argv]
        self.outputs = [Path(moved(str(p))) for p in self.outputs]
        self.inputs = [Path(moved(str(p))) for p in self.inputs]
        self.ws = new_ws

    def roots(self) -> list[Path]:
        return [self.ws, self.outside]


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
        import torch  # noqa: F401 - imported once here, not in every forked child

        import admbench.cli.main  # noqa: F401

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
            outside = work / "outside"
            outside.mkdir()
            (outside / "canary.txt").write_text("written before the run; must stay as it is\n")
            if kind.setup is not None:
                kind.setup(ws)
            rng = random.Random(seed)
            if mutation not in SCENARIOS:
                target = kind.target_path(ws)
                data = target.read_bytes()
                target.unlink()  # the copy may be a link into the base: never write through it
                target.write_bytes(MUTATIONS[mutation](data, rng, kind.binary))
            case = Case.of(kind, ws, outside)  # after the mutation: a command line may be read from the file
            if mutation in SCENARIOS:
                SCENARIOS[mutation](case, rng)
            before = snapshot(case.roots())
            runner = _as_process if case.env else _forked
            outcome, detail = runner(case, before, self.time_limit)
            if outcome in BAD and self.keep is not None:
                dest = self.keep / f"{kind.name}-{mutation}-{seed}"
                shutil.copytree(work, dest, symlinks=True, dirs_exist_ok=True)
        finally:
            shutil.rmtree(work, ignore_errors=True)
        detail = detail.encode("utf-8", errors="backslashreplace").decode("utf-8")  # no lone surrogates
        return Outcome(kind.name, mutation, seed, outcome, detail, time.perf_counter() - t0)


# ---------------------------------------------------------------- running one case


def _call_main(argv: list[str]) -> tuple[int | None, str, str | None]:
    """(exit code, stderr, None) of `main(argv)`, or (None, stderr, where and what) when an exception escaped."""
    from admbench.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return main(argv), err.getvalue(), None
    except BaseException:  # noqa: BLE001 - exactly what the fuzzer looks for
        frame = traceback.extract_tb(sys.exc_info()[2])[-1]
        where = f"{Path(frame.filename).name}:{frame.lineno}"
        return None, err.getvalue(), f"{where}: {traceback.format_exc().strip().splitlines()[-1][:300]}"


def _judge(case: Case, code: int | None, text: str, crash: str | None, grown: int) -> tuple[str, str]:
    kind = case.kind
    if crash is not None:
        return "traceback", crash
    if "Traceback (most recent call last)" in text:
        return "traceback", _last_frame(text)
    if grown > MEMORY_LIMIT:
        return "traceback", (f"memory: the run grew by {grown >> 20} MiB, more than {MEMORY_LIMIT >> 20} MiB "
                             f"(exit {code}: {text.strip().splitlines()[-1][:200] if text.strip() else ''})")
    lines = [line for line in text.strip().splitlines() if line.strip()]
    if code == 0:
        if case.refuse is not None:
            return "silent_damage", f"exit 0 although {case.refuse}"
        if not case.judge:
            return "clean", ""
        try:
            problem = kind.damage(case.ws)
        except Exception as exc:  # noqa: BLE001 - a result the check cannot even read is damaged
            problem = f"result unreadable: {type(exc).__name__}: {str(exc)[:200]}"
        return ("silent_damage", problem) if problem else ("clean", "")
    last = lines[-1] if lines else ""
    errors = [line for line in lines if line.startswith("error:")]
    names = [n for n in (*kind.error_names(), *case.names) if n.strip()]
    if code == 2 and errors == [last] and any(name in last for name in names):
        return "clear_error", last[:300]
    return "unclear_error", f"exit {code}: {' | '.join(lines[-3:])[:300]}"


def _last_frame(text: str) -> str:
    """``file:line: last line`` of the last traceback in ``text``."""
    lines = text.strip().splitlines()
    frames = [line.strip() for line in lines if line.strip().startswith('File "')]
    where = ""
    if frames:
        name, _, rest = frames[-1][6:].partition('", line ')
        where = f"{Path(name).name}:{rest.split(',')[0]}: "
    return (where + lines[-1])[:300]


def _forked(case: Case, before: dict, time_limit: float) -> tuple[str, str]:
    """Run the case in a forked child; the write check runs there between `main` and the damage check."""
    def child() -> tuple[str, str]:
        _limit_address_space()
        rss = _memory("VmRSS")
        code, text, crash = _call_main(case.argv)
        writes = unsafe_writes(case, before, snapshot(case.roots()))
        outcome, detail = _judge(case, code, text, crash, _memory("VmHWM") - rss)
        return _with_writes(writes, outcome, detail)

    outcome, detail = _in_child(child, time_limit)
    if detail.startswith(("hang:", "child died", "harness:")):  # the child could not check its writes
        return _with_writes(unsafe_writes(case, before, snapshot(case.roots())), outcome, detail)
    return outcome, detail


def _as_process(case: Case, before: dict, time_limit: float) -> tuple[str, str]:
    """Run the case as `python -c main(...)` with its environment; judge the result in a forked child."""
    env = {**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", **case.env}
    code = "import sys; from admbench.cli.main import main; sys.exit(main(sys.argv[1:]))"
    try:
        proc = subprocess.run([sys.executable, "-c", code, *case.argv], env=env, capture_output=True,
                              timeout=time_limit, cwd=case.ws.parent)
    except subprocess.TimeoutExpired:
        writes = unsafe_writes(case, before, snapshot(case.roots()))
        return _with_writes(writes, "traceback", f"hang: no result after {time_limit:.0f} s")
    text = proc.stderr.decode("utf-8", errors="backslashreplace")
    writes = unsafe_writes(case, before, snapshot(case.roots()))
    outcome, detail = _in_child(lambda: _judge(case, proc.returncode, text, None, 0), time_limit)
    return _with_writes(writes, outcome, detail)


def _with_writes(writes: str | None, outcome: str, detail: str) -> tuple[str, str]:
    if writes is None:
        return outcome, detail
    return "unsafe", f"{writes} ({outcome}{': ' + detail if detail else ''})"[:500]


def _memory(field_name: str) -> int:
    """A size in bytes from /proc/self/status (VmRSS, VmHWM, VmSize); 0 where there is none."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field_name + ":"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def _limit_address_space() -> None:
    try:
        import resource

        size = _memory("VmSize")
        if size:
            resource.setrlimit(resource.RLIMIT_AS, (size + ADDRESS_SPACE, resource.RLIM_INFINITY))
    except (ImportError, ValueError, OSError):
        pass


# ---------------------------------------------------------------- writes outside the outputs


def snapshot(roots: list[Path]) -> dict[str, tuple]:
    """Every entry below ``roots`` (links not followed): a link's target, a folder, a file's size, mtime and
    SHA-256."""
    out: dict[str, tuple] = {}
    for root in roots:
        for folder, dirs, files in os.walk(root):
            for name in dirs + files:
                path = os.path.join(folder, name)
                try:
                    st = os.lstat(path)
                    if stat.S_ISLNK(st.st_mode):
                        out[path] = ("link", os.readlink(path))
                    elif stat.S_ISDIR(st.st_mode):
                        out[path] = ("folder",)
                    else:
                        out[path] = ("file", st.st_size, st.st_mtime_ns, _sha256(path))
                except OSError as exc:
                    out[path] = ("unreadable", exc.errno)
    return out


def _sha256(path: str) -> str | None:
    import hashlib

    try:
        with open(path, "rb") as fh:
            return hashlib.file_digest(fh, "sha256").hexdigest()
    except OSError:
        return None


def _below(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def unsafe_writes(case: Case, before: dict, after: dict) -> str | None:
    """What the run changed outside its outputs or in its inputs (the first few, relative to the folder of the
    workspace), or None."""
    bad = []
    for key in sorted(before.keys() | after.keys()):
        if before.get(key) == after.get(key):
            continue
        path = Path(key)
        inside_input = any(_below(path, i) for i in case.inputs)
        if any(_below(path, o) for o in case.outputs) and (
                not inside_input or (case.kind.new_inside and key not in before and path in case.outputs)):
            continue
        verb = "created" if key not in before else "removed" if key not in after else "changed"
        bad.append(f"{verb} {os.path.relpath(key, case.ws.parent)}" + (" (an input)" if inside_input else ""))
    if not bad:
        return None
    return "wrote outside the outputs: " + ", ".join(bad[:3]) + (f" and {len(bad) - 3} more" if len(bad) > 3 else "")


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
    """``per_kind`` inputs of each kind, cycling through the kind's mutations and scenarios (offset per kind),
    seeds from ``seed``. ``every_mutation`` (the fast subset) cycles through the kind's `GENERIC` mutations
    only (all of its mutations when it has none) and adds one input for each other mutation or scenario of
    the kind that the cycle left out."""
    names = kinds or list(KINDS)
    out = []
    for ki, kind in enumerate(names):
        muts = list(KINDS[kind].mutations)
        cycle = [m for m in muts if m in GENERIC] if every_mutation else muts
        cycle = cycle or muts
        for i in range(per_kind):
            out.append((kind, cycle[(ki + seed + i) % len(cycle)], seed * 100003 + ki * 1009 + i))
        if every_mutation:
            tried = {m for k, m, _ in out if k == kind}
            for j, mutation in enumerate(m for m in muts if m not in tried and m not in GENERIC):
                out.append((kind, mutation, seed * 100003 + ki * 1009 + per_kind + j))
    return out
