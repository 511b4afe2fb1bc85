"""A command's examples, shown at the end of its `--help` (one runnable command per line).

Each line is printed as written (no rewrapping, rich markup escaped), so it can be copied into a shell;
`tests/test_cli_examples.py` parses every one with its command's own parser, so an example cannot name an
option the command does not have. Keep lines under 76 characters: `--help` at 80 columns shows them whole.
"""

from __future__ import annotations


def examples(*lines: str) -> str:
    """The epilog text of a command: a heading and its example command lines."""
    from rich.markup import escape

    return "Examples:\n\n" + "\n".join(escape(line) for line in lines)
