"""Mutations of what surrounds an input rather than of its bytes: each is ``(case, rng) -> None``.

A scenario changes the `Case` a kind's clean workspace gives (see harness.py): the command line, the
workspace's layout (symbolic links, an output placed on or inside an input) or the environment the
command runs in. They are listed by the kinds that have what they need (`FileKind.outputs`, `inputs`,
`subdirs`, `name_arg`, `plot_argv`), beside the byte mutations of tests/fuzz/mutations.py, and are
deterministic given their rng.

- paths and symbolic links: the output is a link to an input or to the folder ``outside`` beside the
  workspace, is an input, lies inside an input folder, or is an earlier output of the same command whose
  subfolder (`trajectories/`, `ground_truth/`) is such a link; an exit 0 is judged by the write check
  alone (the kind's damage check reads the usual output path);
- names: a name the command makes a path of (`-s`, `--names`, `--name`) that would be a path, is empty or
  holds a backslash or a control character; it must be refused;
- environment: a 5-column terminal, a matplotlib backend that does not exist, the C locale with an ASCII
  stdout and a workspace whose path is not ASCII; the command runs as its own process (the variables
  are read at interpreter start or import) and must give the clean result.
"""

from __future__ import annotations

import os
import random
import shutil
from collections.abc import Callable
from pathlib import Path

from tests.fuzz.mutations import PATH_NAMES

Scenario = Callable[["Case", random.Random], None]  # noqa: F821 - harness.Case (imported there, not here)


def _link(path: Path, target: Path) -> None:
    """``path`` (removed first if it is there) as a symbolic link to ``target``."""
    if path.is_symlink() or path.is_file():
        path.unlink()
    elif path.exists():
        shutil.rmtree(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    os.symlink(target, path)


def _path_case(case, new_output: Path | None = None) -> Path:
    """The case's (first) output; ``new_output`` replaces it in the command line and as the place it may write."""
    out = case.outputs[0]
    if new_output is not None:
        case.argv = [str(new_output) if a == str(out) else a for a in case.argv]
        case.outputs[0] = new_output
    case.judge = False
    case.names += [out.name, Path(case.outputs[0]).name]
    return out


def out_link_input(case, rng: random.Random) -> None:
    """The output is a symbolic link to one of the command's inputs (a file or a folder)."""
    out = _path_case(case)
    target = rng.choice(case.inputs)
    _link(out, target)
    case.names.append(target.name)


def out_link_outside(case, rng: random.Random) -> None:
    """The output is a symbolic link to the folder beside the workspace, a new folder there (a dangling link)
    or a file there."""
    out = _path_case(case)
    _link(out, rng.choice([case.outside, case.outside / "new", case.outside / "canary.txt"]))


def out_is_input(case, rng: random.Random) -> None:
    """The output named on the command line is one of the inputs (`eval --json` onto a trajectory it scores,
    `predict` into the store it reads)."""
    target = rng.choice(case.inputs)
    _path_case(case, target)
    case.names.append(target.name)


def out_inside_input(case, rng: random.Random) -> None:
    """The output lies inside an input folder (a store, a bag folder, a dataset, a prediction folder)."""
    folders = [i for i in case.inputs if i.is_dir()]
    target = rng.choice(folders or case.inputs)
    _path_case(case, target / f"fuzz-{case.outputs[0].name}")
    case.names.append(target.name)


def subdir_link(case, rng: random.Random) -> None:
    """The output is an earlier output of the same request (`FileKind.prior`, so it is reused) whose subfolder
    (`FileKind.subdirs`) is a link to the folder beside the workspace, to an input folder or to the same
    subfolder of the prior output (neither output nor input of this command); half the time with
    `--overwrite`."""
    kind = case.kind
    out = _path_case(case)
    if out.exists():
        shutil.rmtree(out)
    shutil.copytree(case.ws / kind.prior, out, symlinks=True)
    sub = rng.choice(kind.subdirs)
    folders = [i for i in case.inputs if i.is_dir()]
    target = rng.choice([case.outside, case.outside / "new", case.ws / kind.prior / sub, *folders])
    _link(out / sub, target)
    case.names.append(sub)
    if rng.random() < 0.5:
        case.argv.append("--overwrite")


def path_name(case, rng: random.Random) -> None:
    """The name option (`FileKind.name_arg`) given a name that would be a path, an empty one, or one holding a
    backslash or a control character: it must be refused."""
    option, token = case.kind.name_arg
    bad = rng.choice(PATH_NAMES)
    if token is None:
        case.argv += [option, bad]
    else:
        at = case.argv.index(option)
        assert case.argv[at + 1] == token, (option, token, case.argv)
        case.argv[at + 1] = bad
    case.refuse = f"{option} {bad!r} is not a name a path may be made of"
    case.names += [option, repr(bad)]


def env_columns(case, rng: random.Random) -> None:
    """A terminal 5 columns wide (and 3 lines high): tables, progress and help must still come out."""
    case.env.update(COLUMNS="5", LINES="3")


def env_mplbackend(case, rng: random.Random) -> None:
    """A matplotlib backend that does not exist, with the kind's plotting command line (`FileKind.plot_argv`)."""
    case.env["MPLBACKEND"] = "nonexistent"
    if case.kind.plot_argv is not None:
        case.argv = case.kind.plot_argv(case.ws)
        case.outputs += [case.ws / p for p in case.kind.plot_outputs]


#: A folder name holding Latin, Greek, CJK and a combining character.
NON_ASCII = "wś-ü-Ω-東\u0301"


def env_ascii(case, rng: random.Random) -> None:
    """The C locale with an ASCII stdout (`LC_ALL=C PYTHONIOENCODING=ascii`) and a workspace whose path is not
    ASCII (every path on the command line and in the messages)."""
    case.relocate(case.ws.with_name(NON_ASCII))
    case.env.update(LC_ALL="C", LANG="C", PYTHONIOENCODING="ascii")


PATHS: dict[str, Scenario] = {"out_link_input": out_link_input, "out_link_outside": out_link_outside,
                              "out_is_input": out_is_input, "out_inside_input": out_inside_input,
                              "subdir_link": subdir_link}
NAMES: dict[str, Scenario] = {"path_name": path_name}
ENV: dict[str, Scenario] = {"env_columns": env_columns, "env_mplbackend": env_mplbackend, "env_ascii": env_ascii}
SCENARIOS: dict[str, Scenario] = {**PATHS, **NAMES, **ENV}
