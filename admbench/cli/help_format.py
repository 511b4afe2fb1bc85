"""How `--help` shows an option: a flag (`--quiet`, `--plots/--no-plots`, `--help`) takes no value, so no type.

Typer prints a type placeholder for every option, `<bool>` for flags too, which reads as though the flag wanted a
value (`--quiet <bool>`). `flags_take_no_value` leaves it out for flags; `tests/test_cli_vocabulary.py` reads every
command's help for it.
"""

from __future__ import annotations


def flags_take_no_value() -> None:
    """Show no type after a flag in `--help` (idempotent; a typer without the hook is left as it is)."""
    from typer.core import TyperOption

    shown = getattr(TyperOption, "display_type_rich", None)
    if shown is None or getattr(shown, "admbench_flags", False):
        return

    def display_type_rich(self, ctx):
        if getattr(self, "is_flag", False) and not getattr(self, "count", False):
            return None
        return shown(self, ctx)

    display_type_rich.admbench_flags = True
    TyperOption.display_type_rich = display_type_rich
