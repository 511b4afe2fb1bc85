"""The `admbench` command line: one Typer app, one sub-command module per stage."""
