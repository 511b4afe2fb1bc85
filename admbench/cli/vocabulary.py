"""The option words every command shares, and notices for older spellings (the table: docs/conventions.md,
"Command-line vocabulary"; `tests/test_cli_vocabulary.py` walks every command against it).

Every command that takes sequences declares them with `sequences_option`, `seq_alias` and `sequence_alias`
and reads them with `wanted_sequences`, so `-s`, `--sequences`, `--seq` and `--sequence` mean the same
everywhere (the last two hidden, with a notice). Training splits are named `--train-sequences`,
`--val-sequences` and `--test-sequences` and read with `split_option`; every other comma-list option is read
with `comma_list`.

What a command writes is `-o/--out`. Where it used to be a positional argument (`predict RUN STORE OUT`) or an
option was renamed (`--span`: `--degrade-span`), the older spelling stays as a hidden parameter and the command
is registered with `cls=renamed_command(...)`: the older spelling fills the new one, with a notice, and giving
both is an error. Progress is silenced with `-q/--quiet` (`quiet_option`; the older `--no-progress` still works).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import typer
from typer.core import TyperCommand

from admbench.errors import ConfigError, InputError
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


def out_option(help: str, default=...):
    """`-o/--out`: what the command writes (required unless ``default`` is given)."""
    return typer.Option(default, "--out", "-o", help=help)


def positional_out():
    """The output as a last positional argument, the older spelling of `-o/--out` (hidden): declared as
    ``legacy_out`` in a command registered with `renamed_command(RENAMED_OUT)`."""
    return typer.Argument(None, hidden=True, metavar="OUT", help="Older spelling of -o/--out.")


def quiet_option(help: str = "No progress display."):
    """`-q/--quiet`: no progress bar or progress lines (the results are still printed)."""
    return typer.Option(False, "--quiet", "-q", help=help)


def progress_alias():
    """The older `--progress/--no-progress` (hidden): `--no-progress` is `--quiet`."""
    return typer.Option(None, "--progress/--no-progress", hidden=True, help="Older spelling of --quiet.")


def show_progress(quiet: bool, progress: bool | None = None) -> bool:
    """Whether to draw progress: not with `--quiet`, nor with the older `--no-progress`."""
    return not quiet and progress is not False


@dataclass(frozen=True)
class Renamed:
    """An older spelling kept as the hidden parameter ``old``, filling the parameter ``new`` (spelled ``flag``);
    ``words`` names the older spelling in the notice (``{value}``: the value given)."""

    old: str
    new: str
    flag: str
    words: str


#: The output given as the last positional argument (`positional_out`), now `-o/--out`.
RENAMED_OUT = Renamed("legacy_out", "out", "-o", "the output as an argument ({value})")


class RenamedCommand(TyperCommand):
    """A command whose parameters in `renamed` keep an older spelling: given alone, its value fills the new one
    (a notice on stderr says the new spelling); given with the new one, it is an error. The hidden older
    spellings are left out of the usage line too."""

    renamed: tuple[Renamed, ...] = ()

    def parse_args(self, ctx, args):
        if not ctx.resilient_parsing:   # not during shell completion
            self._take_older_spellings(ctx, list(args))
        return super().parse_args(ctx, args)

    def _take_older_spellings(self, ctx, args: list[str]) -> None:
        try:
            given, _, _ = self.make_parser(ctx).parse_args(args=args)
        except Exception:   # the parse proper reports what is wrong with the command line
            return
        if given.get("help"):
            return
        for r in self.renamed:
            value = given.get(r.old)
            if value is None:
                continue
            words = r.words.format(value=value)
            if given.get(r.new) is not None:
                raise ConfigError(f"{r.flag} {given[r.new]} and {words} are both given; give it once, as {r.flag}")
            legacy_notice(words, f"{r.flag} {value}")
            ctx.default_map = {**(ctx.default_map or {}), r.new: value}

    def collect_usage_pieces(self, ctx) -> list[str]:
        pieces = [self.options_metavar] if self.options_metavar else []
        for param in self.get_params(ctx):
            if not getattr(param, "hidden", False):
                pieces.extend(param.get_usage_pieces(ctx))
        return pieces


def renamed_command(*renamed: Renamed) -> type[RenamedCommand]:
    """The command class (`app.command(name, cls=...)`) of a command keeping these older spellings."""
    return type("RenamedCommand", (RenamedCommand,), {"renamed": tuple(renamed)})
