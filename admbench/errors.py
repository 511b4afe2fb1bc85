"""User-facing errors: one clear message naming the file, line or frame and the problem.

The CLI prints them without a traceback and exits with status 2; anything else is a bug and
keeps its traceback.
"""

from __future__ import annotations

from pathlib import Path


class AdmbenchError(Exception):
    """Base class for errors caused by the user's input or environment, not by admbench itself."""


class InputError(AdmbenchError):
    """Bad input data: names where (file, line or frame) and what is wrong."""

    def __init__(self, problem: str, path: str | Path | None = None, line: int | None = None,
                 frame: int | None = None):
        self.problem, self.path, self.line, self.frame = problem, path, line, frame
        where = []
        if path is not None:
            where.append(str(path))
        if line is not None:
            where.append(f"line {line}")
        if frame is not None:
            where.append(f"frame {frame}")
        super().__init__(f"{', '.join(where)}: {problem}" if where else problem)


class ConfigError(AdmbenchError):
    """A configuration file or override that cannot be used."""
