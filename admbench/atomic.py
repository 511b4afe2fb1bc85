"""Whole-file writes that a crash or kill can never leave half done (temp file in the same folder + rename).

Every writer of a file that a reader could take for complete goes through here: `write_text_atomic` for
text, `write_atomic` for writers that want a path of their own (``torch.save``, a zip archive). ``fsync``
puts the bytes on disk before the rename, for files a power cut must not leave empty (checkpoints, the
store's progress journal); without it a crash of admbench itself still leaves the old file or the new one.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_atomic(path: str | Path, write: Callable[[Path], object], *, fsync: bool = False,
                 temp: str | Path | None = None) -> None:
    """Call ``write(tmp)`` to fill a temporary file beside ``path``, then rename it onto ``path``.

    The temporary is a fresh hidden ``.NAME.*.tmp``, or ``temp`` where the caller names it in its own
    messages; it is removed when ``write`` (or anything after it) fails. The file gets the mode a plain
    write would give (the umask's).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if temp is None:
        fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        os.close(fd)
        tmp = Path(name)
    else:
        tmp = Path(temp)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())   # mkstemp makes 0600; a plain write would give the umask's mode
        if fsync:
            _fsync(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | Path, text: str, *, fsync: bool = False) -> None:
    """Write ``text`` (UTF-8) to ``path`` so that readers see the old file or the new one, never a part."""
    write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"), fsync=fsync)
