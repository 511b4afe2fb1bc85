"""What admbench may delete: only a folder it wrote itself, of the kind asked for, holding no input.

Every output folder admbench writes carries a marker file (`admbench_output.json`: kind, version,
time) written when the folder is created; a store is recognised by its Zarr root attribute
`admbench_format` instead. `--overwrite` goes through `remove_owned`, which refuses, in one line
naming the folder and the reason, anything that is not marked as that kind of output, that equals or
contains an input path, or that is reached through a symbolic link.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from admbench import json_io
from admbench.atomic import write_text_atomic
from admbench.errors import AdmbenchError

#: Marker file name at the top of every admbench output folder but stores.
MARKER = "admbench_output.json"
#: Kind name of a Zarr store (recognised by its root attribute, not by a marker).
STORE = "store"


class OwnershipError(AdmbenchError):
    """A folder admbench was asked to replace is not its own output (or holds an input)."""


def write_marker(folder: str | Path, kind: str, **info: Any) -> Path:
    """Mark ``folder`` as admbench's output of ``kind`` (created if needed); returns the marker path."""
    from admbench import __version__

    folder = Path(folder)
    record = {"admbench_output": kind, "admbench_version": __version__,
              "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), **info}
    path = folder / MARKER
    write_text_atomic(path, json_io.dumps(record, indent=2, default=str))
    return path


def read_marker(folder: str | Path) -> dict[str, Any] | None:
    """The marker record of ``folder``, or None when it has none (or an unreadable one)."""
    try:
        record = json.loads((Path(folder) / MARKER).read_text())
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and isinstance(record.get("admbench_output"), str) else None


def is_store(folder: str | Path) -> bool:
    """True for a Zarr group whose root attributes carry `admbench_format` (complete or interrupted)."""
    try:
        meta = json.loads((Path(folder) / "zarr.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(meta, dict) and "admbench_format" in (meta.get("attributes") or {})


def output_kind(folder: str | Path) -> str | None:
    """Which admbench output ``folder`` is (`store`, or its marker's kind), None for anything else."""
    if is_store(folder):
        return STORE
    record = read_marker(folder)
    return record["admbench_output"] if record else None


def overlapping_input(folder: str | Path, inputs: Iterable[str | Path | None]) -> Path | None:
    """The first of ``inputs`` that ``folder`` equals or contains (None when it holds none of them)."""
    target = Path(folder).resolve()
    for item in inputs:
        if item is None:
            continue
        path = Path(item).resolve()
        if path == target or target in path.parents:
            return Path(item)
    return None


def check_replaceable(folder: str | Path, kinds: str | Iterable[str], inputs: Iterable[str | Path] = ()) -> bool:
    """Raise `OwnershipError` unless ``folder`` may be deleted and rewritten as one of ``kinds``.

    Returns False when there is nothing to delete (no folder, or an empty one), True otherwise. A folder
    that equals or contains an input is refused whatever its marker says.
    """
    folder = Path(folder)
    kinds = (kinds,) if isinstance(kinds, str) else tuple(kinds)
    wanted = " or ".join(kinds)
    if folder.is_symlink():
        raise OwnershipError(f"{folder}: is a symbolic link; admbench does not delete through links, "
                             "pass the folder it points to or a new one")
    if not folder.exists():
        return False
    inp = overlapping_input(folder, inputs)
    if inp is not None:
        same = folder.resolve() == inp.resolve()
        raise OwnershipError(f"{folder}: {'is' if same else 'contains'} the input {inp}; refusing to delete it, "
                             "choose another output folder")
    if not folder.is_dir():
        raise OwnershipError(f"{folder}: is a file, not an admbench {wanted} folder; refusing to delete it")
    if not any(folder.iterdir()):
        return False
    kind = output_kind(folder)
    if kind is None:
        raise OwnershipError(f"{folder}: not an admbench {wanted} (no {MARKER} or store marker); refusing to "
                             "delete a folder admbench did not write, choose another output folder")
    if kind not in kinds:
        raise OwnershipError(f"{folder}: is an admbench {kind}, not a {wanted}; refusing to delete it")
    return True


def remove_owned(folder: str | Path, kinds: str | Iterable[str], inputs: Iterable[str | Path] = ()) -> None:
    """Delete ``folder`` after `check_replaceable` allowed it (nothing happens when there is nothing)."""
    if check_replaceable(folder, kinds, inputs):
        shutil.rmtree(folder)
