"""A full disk (or quota) while writing becomes one clear `DiskFullError` instead of a raw traceback.

Writers in admbench replace files atomically (temporary file + rename), so a write that runs out
of space leaves the previous state intact; this module only turns the failure into a message
saying what was being written and what is safe to do next.
"""

from __future__ import annotations

import errno
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from admbench.errors import AdmbenchError

NO_SPACE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG}
#: torch.save to a path reports a failed fwrite only as this RuntimeError text (no errno).
_TORCH_WRITE_FAILED = ("file write failed", "No space left on device", "unexpected pos")


class DiskFullError(AdmbenchError):
    """The device ran out of space (or quota) while admbench was writing."""


def is_disk_full(exc: BaseException) -> bool:
    """True for ENOSPC / EDQUOT / EFBIG, also when torch or a worker wrapped it in another exception."""
    seen = 0
    while exc is not None and seen < 8:
        if isinstance(exc, OSError) and exc.errno in NO_SPACE_ERRNOS:
            return True
        if isinstance(exc, RuntimeError) and any(text in str(exc) for text in _TORCH_WRITE_FAILED):
            return True
        exc, seen = exc.__cause__ or exc.__context__, seen + 1
    return False


@contextmanager
def reporting_disk_full(target: str | Path, what: str, then: str) -> Iterator[None]:
    """Re-raise a full-disk failure inside the block as `DiskFullError` naming ``target``."""
    try:
        yield
    except (OSError, RuntimeError) as exc:
        if not is_disk_full(exc):
            raise
        raise DiskFullError(f"{target}: no space left on the device while writing {what}; {then}") from None
