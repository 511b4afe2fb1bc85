"""The option words every command shares: `--sequences 05,07` (comma list, `-s`), and notices for older spellings."""

from __future__ import annotations

from typing import Iterable, Optional

import typer

SEQUENCES_HELP = "Comma list of sequences, e.g. 05,07,10 (may be repeated)."


def parse_sequences(*values: Optional[Iterable[str] | str]) -> list[str] | None:
    """Flatten comma lists and repeated options into one ordered list without repeats; None when nothing given."""
    out: list[str] = []
    for value in values:
        if value is None:
            continue
        for item in [value] if isinstance(value, str) else value:
            out.extend(v.strip() for v in item.split(",") if v.strip() and v.strip() not in out)
    return out or None


def legacy_notice(old: str, new: str) -> None:
    """Say once, on stderr, that an older option spelling was used and what replaces it."""
    typer.echo(f"note: {old} is now {new} (the old spelling still works)", err=True)
