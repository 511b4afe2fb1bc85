"""The option words every command shares: `--sequences 05,07` (comma list, `-s`), and notices for older spellings.

Every command that takes sequences declares them with `sequences_option`, `seq_alias` and `sequence_alias`
and reads them with `wanted_sequences`, so `-s`, `--sequences`, `--seq` and `--sequence` mean the same
everywhere (the last two hidden, with a notice). Training splits are named `--train-sequences`,
`--val-sequences` and `--test-sequences` (`tests/test_cli_vocabulary.py` walks every command for these) and
read with `split_option`; every other comma-list option is read with `comma_list`.
"""

from __future__ import annotations

from collections.abc import Iterable

import typer

from admbench.errors import InputError
from admbench.output_paths import check_name

SEQUENCES_HELP = "Comma list of sequences, e.g. 05,07,10 (may be repeated)."
_OLDER = "Older spelling of --sequences."


def sequences_option(help: str = SEQUENCES_HELP):
    """`-s/--sequences`: a comma list, repeatable."""
    return typer.Option(None, "--sequences", "-s", help=help)


def seq_alias():
    """The hidden older spelling `--seq`."""
    return typer.Option(None, "--seq", hidden=True, help=_OLDER)


def sequence_alias():
    """The hidden older spelling `--sequence`."""
    return typer.Option(None, "--sequence", hidden=True, help=_OLDER)


def comma_list(*values: Iterable[str] | str | None) -> list[str]:
    """Every item of comma lists and repeated options, in order, repeats kept (where the count matters: one
    name per bag, one per run)."""
    out: list[str] = []
    for value in values:
        if value is None:
            continue
        for item in [value] if isinstance(value, str) else value:
            out.extend(v.strip() for v in item.split(",") if v.strip())
    return out


def parse_sequences(*values: Iterable[str] | str | None) -> list[str] | None:
    """Flatten comma lists and repeated options into one ordered list without repeats; None when nothing given.
    Each name is checked where it enters (it becomes a path: `../x` is refused, `output_paths.check_name`)."""
    return [check_name(name) for name in dict.fromkeys(comma_list(*values))] or None


def split_option(value: str | None) -> list[str] | None:
    """A split's sequences (`--val-sequences 05,07`): None when the option is not given (the stores' split
    decides), an empty list when it is given empty (`--val-sequences ''`: none)."""
    return None if value is None else parse_sequences(value) or []


def wanted_sequences(sequences, seq=None, sequence=None, example: str = "05,07") -> list[str] | None:
    """The sequences asked for under any spelling (a notice for each older one used); None when none given."""
    if seq:
        legacy_notice("--seq", f"--sequences {example}")
    if sequence:
        legacy_notice("--sequence", f"--sequences {example}")
    wanted = parse_sequences(sequences, seq, sequence)
    given = [v for v in (sequences, seq, sequence) if v is not None and v != []]
    if wanted is None and given:   # `-s ''` is a typo, not "every sequence"
        raise InputError("-s/--sequences: give at least one sequence name (the value given is empty)")
    return wanted


def legacy_notice(old: str, new: str) -> None:
    """Say once, on stderr, that an older option spelling was used and what replaces it."""
    typer.echo(f"note: {old} is now {new} (the old spelling still works)", err=True)
