"""Counting a dataset's frame files cheaply: names from `os.scandir` (no stat of each file), a few sizes."""

from __future__ import annotations

import os
from pathlib import Path


def file_names(folder: Path, suffixes: tuple[str, ...]) -> list[str] | None:
    """Names of the files in ``folder`` ending in one of ``suffixes`` (case-insensitive), sorted; None when there
    is no such folder. The entry types come with the directory listing, so no file is stat'ed."""
    try:
        with os.scandir(folder) as entries:
            return sorted(e.name for e in entries if e.name.lower().endswith(suffixes) and e.is_file())
    except (FileNotFoundError, NotADirectoryError):
        return None


def spread(names: list[str], count: int = 3) -> list[str]:
    """Up to ``count`` names spread over the list: the first, the middle, the last."""
    if not names:
        return []
    picks = sorted({0, len(names) // 2, len(names) - 1}) if count >= 3 else [0]
    return [names[i] for i in picks[:count]]


def child_folders(folder: Path) -> list[str]:
    try:
        with os.scandir(folder) as entries:
            return sorted(e.name for e in entries if e.is_dir())
    except (FileNotFoundError, NotADirectoryError):
        return []
