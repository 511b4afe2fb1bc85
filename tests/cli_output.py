"""Checks shared by the tests of refusals: a folder's exact contents, and one clear error line."""

from __future__ import annotations

from pathlib import Path


def snapshot(folder: Path) -> dict[str, bytes | None]:
    """Every file under ``folder`` with its bytes (folders as None): equal snapshots mean nothing was touched."""
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None) for p in sorted(folder.rglob("*"))}


def one_error_line(capsys, where) -> str:
    """The command's stderr is one `error:` line naming ``where``, with no traceback; returns it."""
    err = capsys.readouterr().err.strip()
    lines = err.splitlines()
    assert "Traceback" not in err and len(lines) == 1 and lines[0].startswith("error: "), err
    assert str(where) in lines[0], err
    return lines[0]
