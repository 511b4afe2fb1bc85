"""One writer per folder: a lock file naming its holder (pid, host, start time).

Stores use it (one preprocess run per store), and so do training run folders and seed sets
(``writer``/``target`` name them in the messages, ``error`` is the exception raised). A second
writer stops with a message naming the holder. A lock left by a process of this host that no
longer runs (a killed run) is taken over, and the takeover is reported.
"""

from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path

from admbench import json_io
from admbench.store.format import StoreError

#: Lock file name inside the store directory.
LOCK_FILE = "admbench.lock"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError):  # OverflowError: beyond any pid, so no process of this host
        return False
    except PermissionError:
        return True
    return True


def read_holder(store: Path) -> dict | None:
    """The lock's holder record, or None when the store is not locked."""
    try:
        return json.loads((Path(store) / LOCK_FILE).read_text())
    except (FileNotFoundError, NotADirectoryError):  # no lock there (a file in the way is the writer's problem)
        return None
    except (OSError, ValueError):
        return {"pid": None, "host": "?", "started": "?"}


def describe(holder: dict) -> str:
    return f"pid {holder.get('pid')} on host {holder.get('host')}, started {holder.get('started')}"


class StoreLock:
    """Hold the write lock of the folder at `path` (created if needed); by default a store's.

    ``writer`` and ``target`` name the holder and the folder in messages (``"another preprocess run is
    writing this store"``); ``error`` is the exception class raised when the lock is taken.
    """

    def __init__(self, path: str | Path, *, writer: str = "preprocess run", target: str = "store",
                 error: type[Exception] = StoreError):
        self.path = Path(path)
        self.file = self.path / LOCK_FILE
        self.notice: str | None = None
        self.held = False
        self.writer, self.target, self.error = writer, target, error

    def check_free(self) -> None:
        """Raise if another live process holds the lock; note a stale one (taken over by `acquire`)."""
        holder = read_holder(self.path)
        if holder is None:
            return
        same_host = holder.get("host") == socket.gethostname()
        pid = holder.get("pid")
        if same_host and isinstance(pid, int) and pid != os.getpid() and not _alive(pid):
            self.notice = (f"{self.path}: took over the lock of a run that no longer runs ({describe(holder)})")
            return
        raise self.error(f"{self.path}: another {self.writer} is writing this {self.target} ({describe(holder)}); "
                         f"wait for it to finish, or if it is dead on another host delete {self.file}")

    def acquire(self) -> None:
        self.check_free()
        self.path.mkdir(parents=True, exist_ok=True)
        record = {"pid": os.getpid(), "host": socket.gethostname(),
                  "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        if self.notice:
            self.file.unlink(missing_ok=True)
        try:
            fd = os.open(self.file, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            raise self.error(f"{self.path}: another {self.writer} took the lock just now "
                             f"({describe(read_holder(self.path) or {})})") from None
        with os.fdopen(fd, "w") as fh:
            fh.write(json_io.dumps(record))
        self.held = True

    def release(self) -> None:
        if self.held:
            holder = read_holder(self.path)
            if holder and holder.get("pid") == os.getpid() and holder.get("host") == socket.gethostname():
                self.file.unlink(missing_ok=True)
            self.held = False
