"""A folder that this test process really cannot write into, also as root.

Root ignores permission bits but not the immutable attribute, so as root the folder gets `chattr +i`;
`make_read_only` returns False only where neither works (root on a file system without the attribute)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path


def make_read_only(folder: Path) -> bool:
    """Make ``folder`` unwritable for this process; False where the OS cannot."""
    if os.geteuid() != 0:
        folder.chmod(0o555)
        return True
    try:
        subprocess.run(["chattr", "+i", str(folder)], check=True, capture_output=True)
    except (OSError, subprocess.CalledProcessError):
        return False
    return True


def make_writable(folder: Path) -> None:
    """Undo `make_read_only` (so pytest can remove the folder)."""
    if os.geteuid() != 0:
        folder.chmod(0o755)
    else:
        subprocess.run(["chattr", "-i", str(folder)], capture_output=True)
