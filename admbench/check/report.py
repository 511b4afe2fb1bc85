"""The report of `admbench check`: what each sequence holds, its problems, what to fetch and what still works.

A `Problem` names its file, says what is wrong and which streams or options it stops (`blocks`, tags the
dataset's checker defines), and for KITTI the archive that holds the file (`fetch`). `Report.works` tries the
preprocess options a checker offers against every sequence's problems, so the report can say which command
runs as it is and which still would without a stream, a source or a sequence.
"""

from __future__ import annotations

import shlex
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Problem:
    """Something a preprocess needs that is missing, inconsistent or damaged, named by its file."""

    path: str
    message: str
    blocks: frozenset[str]  #: what it stops (tags of the dataset's checker, e.g. "base", "rgb", "imu_extract")
    fetch: tuple[str, ...] = ()  #: archives that hold the file (KITTI), in the order to fetch them
    kind: str = "missing"  #: missing | mismatch | damaged | unavailable
    only_for: str = ""  #: the option that alone needs it (e.g. "--imu-source sync"); "" = the default needs it

    def line(self) -> str:
        fetch = f" [fetch {', '.join(self.fetch)}]" if self.fetch else ""
        only = f"(only for {self.only_for}) " if self.only_for else ""
        return f"{only}{self.kind}: {self.path}: {self.message}{fetch}"

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "path": self.path, "message": self.message, "blocks": sorted(self.blocks),
                "fetch": list(self.fetch), "only_for": self.only_for or None}


@dataclass
class Unit:
    """One sequence (KITTI) or town / sequence (CARLA-Loc): what was found, and its problems."""

    name: str
    group: str = ""  #: what the preprocess option picking units names it by (CARLA-Loc: its town); "" = name
    lines: list[str] = field(default_factory=list)  #: what it holds, one line per part
    facts: dict[str, Any] = field(default_factory=dict)  #: the same as numbers, for --json
    problems: list[Problem] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def add(self, path: Any, message: str, blocks: Sequence[str], fetch: Sequence[str] = (),
            kind: str = "missing", only_for: str = "") -> None:
        self.problems.append(Problem(str(path), message, frozenset(blocks), tuple(fetch), kind, only_for))


@dataclass(frozen=True)
class Option:
    """A preprocess variant: its command line, what it gives up, and whether a unit's problems stop it."""

    argv: tuple[str, ...]
    gives_up: str
    stopped: Callable[[list[Problem]], bool]
    family: str = ""  #: the report offers the best working option, then the best of another family


@dataclass
class Report:
    """The whole check: header lines, the units, dataset-wide problems and notes, and the preprocess options."""

    dataset: str
    header: list[str] = field(default_factory=list)
    units: list[Unit] = field(default_factory=list)
    problems: list[Problem] = field(default_factory=list)  #: not tied to one unit (no sequences/, no poses/)
    notes: list[str] = field(default_factory=list)
    options: list[Option] = field(default_factory=list)  #: [default, alternatives in order of preference]
    subset_flag: str = "-s"  #: the preprocess option that picks units (KITTI -s, CARLA-Loc --towns)

    def all_problems(self) -> list[Problem]:
        return [*self.problems, *(p for u in self.units for p in u.problems)]

    @property
    def ready(self) -> bool:
        """The default preprocess finds everything it needs (and there is something to preprocess)."""
        return bool(self.units) and not self.problems and not any(self.options[0].stopped(u.problems)
                                                                  for u in self.units)

    def _working_groups(self, option: Option) -> list[str]:
        """The groups (sequences, towns) every unit of which this option runs on, in report order."""
        stopped = {u.group or u.name for u in self.units if option.stopped(u.problems)}
        return [g for g in dict.fromkeys(u.group or u.name for u in self.units) if g not in stopped]

    def alternatives(self) -> list[tuple[str, str]]:
        """(command, what it gives up): the best option that runs on everything and the best of another family;
        then the default restricted to the sequences (towns) it runs on, or, when no option runs on everything,
        the option that runs on the most of them, restricted to those."""
        if self.ready or self.problems or not self.units:
            return []
        groups = list(dict.fromkeys(u.group or u.name for u in self.units))
        out: list[tuple[str, str]] = []
        families: set[str] = set()
        for option in self.options[1:]:
            if option.family not in families and len(self._working_groups(option)) == len(groups):
                out.append((self._command(option.argv), option.gives_up))
                families.add(option.family)
        best: tuple[Option, list[str]] | None = None
        for option in self.options:
            ok = self._working_groups(option)
            if ok and len(ok) < len(groups) and (best is None or len(ok) > len(best[1])):
                best = (option, ok)
        if best is not None and not out:
            option, ok = best
            left = ", ".join(g for g in groups if g not in ok)
            out.append((self._command((*option.argv, self.subset_flag, ",".join(ok))),
                        ", ".join(filter(None, [option.gives_up, f"leaves out {left}"]))))
        elif best is not None and best[0] is self.options[0]:
            left = ", ".join(g for g in groups if g not in best[1])
            out.append((self._command((*best[0].argv, self.subset_flag, ",".join(best[1]))), f"leaves out {left}"))
        return out

    def to_fetch(self) -> list[str]:
        """The archives of the default command's problems (not those another option alone needs), once each."""
        return list(dict.fromkeys(a for p in self.all_problems() if not p.only_for for a in p.fetch))

    @staticmethod
    def _command(argv: Sequence[str]) -> str:
        return " ".join(shlex.quote(a) for a in argv)

    @property
    def command(self) -> str:
        """The default preprocess command."""
        return self._command(self.options[0].argv)

    @property
    def exit_code(self) -> int:
        return 0 if self.ready else 1

    def format(self) -> str:
        out = list(self.header)
        for p in self.problems:
            out.append(f"  {p.line()}")
        for note in self.notes:
            out.append(f"note: {note}")
        previous = None
        for u in self.units:
            if not u.group or u.group != previous:   # a blank line before each sequence, or each town's units
                out.append("")
            previous = u.group
            pad = "  " if u.group and u.group != u.name else ""   # a town's sequences under the town
            out.extend(f"{pad}{line}" for line in u.lines[:1])
            out.extend(f"{pad}  {line}" for line in u.lines[1:])
            out.extend(f"{pad}  {p.line()}" for p in u.problems)
            out.extend(f"{pad}  note: {n}" for n in u.notes)
        out.append("")
        fetch = self.to_fetch()
        if fetch:
            out.append("to fetch:")
            out.extend(f"  {name}" for name in fetch)
        if self.ready:
            out.append(f"ready: {self.command}")
        else:
            out.append(f"not ready: {self.command} would stop "
                       f"({sum(not p.only_for for p in self.all_problems())} problem(s) above)")
            alternatives = self.alternatives()
            if alternatives:
                out.append("still works:")
                out.extend(f"  {cmd}   # {why}" for cmd, why in alternatives)
        return "\n".join(out)

    def as_dict(self) -> dict[str, Any]:
        return {"dataset": self.dataset, "ready": self.ready, "exit_code": self.exit_code,
                "command": self.command, "header": self.header, "notes": self.notes,
                "problems": [p.as_dict() for p in self.problems],
                "units": {u.name: {**u.facts, "problems": [p.as_dict() for p in u.problems], "notes": u.notes}
                          for u in self.units},
                "to_fetch": self.to_fetch(),
                "still_works": [{"command": c, "gives_up": g} for c, g in self.alternatives()]}
