"""The path policy every writer follows: names that become paths are checked, outputs stay inside their folder.

A sequence name (`00`, `Town01/ClearNoon/static`), a `--name`, a zip member or a spec key becomes part of a
path: it is checked where it enters (`check_name`) against one pattern, so `../../x` or `/etc/x` never
reaches a join. A file written below an output folder goes through `output_file`, which refuses a symbolic
link anywhere between the folder and the file (a `trajectories/` link pointing into a dataset would make
admbench write there) and a path that is one of the command's inputs (`refuse_input`).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from admbench.errors import AdmbenchError, InputError

#: One part of a name: a letter or digit, then letters, digits, `_ . + -` (no separator, no `..`).
NAME_PART = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,127}")
#: Longest name accepted (parts joined by `/`).
MAX_NAME = 512


class OutputPathError(AdmbenchError):
    """An output path that would leave its folder, follow a link out of it, or replace an input."""


def name_problem(name: Any, parts: bool = True) -> str | None:
    """Why ``name`` cannot become a path part, or None when it can.

    With ``parts``, a name is one or more parts joined by `/` (CARLA-Loc's `Town01/ClearNoon/static`, a
    subfolder each); without, it is one part."""
    if not isinstance(name, str) or not name:
        return f"{name!r} is not a non-empty text"
    if len(name) > MAX_NAME:
        return f"{name[:40]!r}... is longer than {MAX_NAME} characters"
    for part in (name.split("/") if parts else [name]):
        if not NAME_PART.fullmatch(part):
            return (f"{name!r} is not a valid name (" + ("parts of " if parts else "")
                    + "letters, digits and `_ . + -`, starting with a letter or digit"
                    + (", joined by `/`" if parts else "") + "; no `..`, no absolute path)")
    return None


def check_name(name: Any, what: str = "sequence", parts: bool = True) -> str:
    """``name`` itself, or an `InputError` naming ``what`` it is and why it cannot become a path."""
    why = name_problem(name, parts)
    if why:
        raise InputError(f"{what} name {why}")
    return name


def check_label(label: Any, what: str) -> str:
    """A display name that also becomes a member or file name (evo's `est_name` in a result zip): any text
    but an empty one, a control character, a backslash, an absolute path or a `.` / `..` / empty part."""
    text = label if isinstance(label, str) else ""
    parts = text.split("/")
    if (not text or text.startswith("/") or "\\" in text or any(ord(c) < 32 for c in text)
            or any(part in ("", ".", "..") for part in parts)):
        raise InputError(f"{what} {label!r}: not usable as a name (it becomes a file name inside result zips: no "
                         "`..`, `.` or empty parts, no leading `/`, backslash or control characters)")
    return text


def output_file(root: str | Path, relative: str | Path) -> Path:
    """``root / relative`` for writing: no part of ``relative`` may be absolute or `..`, and no existing path
    from ``root`` down to the file may be a symbolic link (``root`` itself included)."""
    root, relative = Path(root), Path(relative)
    if relative.is_absolute() or ".." in relative.parts:
        raise OutputPathError(f"{root / relative}: would be written outside {root}")
    path = root
    for part in ("", *relative.parts):
        path = path / part if part else path
        if path.is_symlink():
            raise OutputPathError(f"{path}: is a symbolic link inside the output {root}; admbench does not "
                                  "write through links, remove it or choose another output folder")
    return path


def refuse_input(path: str | Path, inputs: Iterable[str | Path | None], what: str = "output",
                 new_inside: bool = False) -> Path:
    """``path`` itself, or an `OutputPathError` when it is (or lies inside) one of ``inputs``.

    ``new_inside``: a file that does not exist yet may be written inside an input folder (a report beside the
    predictions it scores); an existing file there is an input and is never replaced."""
    path = Path(path)
    target = path.resolve()
    for item in inputs:
        if item is None:
            continue
        source = Path(item).resolve()
        inside = source in target.parents and not (new_inside and not path.exists())
        if target == source or inside:
            same = target == source
            raise OutputPathError(f"{path}: {what} {'is' if same else 'lies inside'} the input {item}; refusing to "
                                  "write there, choose another path")
    return path


def refuse_overlap(out: str | Path, inputs: Iterable[str | Path | None]) -> Path:
    """An output folder that is, holds or lies inside one of ``inputs`` (or is a link) is an `OutputPathError`,
    raised before any work starts; returns ``out``."""
    out = Path(out)
    if out.is_symlink():
        raise OutputPathError(f"{out}: the output folder is a symbolic link; give the folder itself")
    target = out.resolve()
    for item in inputs:
        if item is None:
            continue
        source = Path(item).resolve()
        if source == target or source in target.parents or target in source.parents:
            raise OutputPathError(f"{out}: the output would be, hold or lie inside the input {item}; choose another "
                                  "folder")
    return out
