"""A run folder as safe as a store: an ownership marker, one writer at a time, nothing replaced by accident.

- Every run folder carries the ownership marker of kind ``run`` (`admbench.ownership`), written when
  training starts; only such a folder may be cleared by ``overwrite``.
- A writer lock (`admbench.store.lock.StoreLock`, the stores' own) is held for the whole run by a fresh
  run and by ``resume``: a second writer fails at once with one line naming the holder.
- An existing non-empty folder is continued only with ``resume`` and replaced only with ``overwrite``
  (which refuses a folder that is not a run, or that is or holds an input); without either it is one error
  saying which to pass.
- A folder that cannot be written (read-only, not a folder) is one line, not a traceback.

`RunFolder` does the same for a seed set (kind ``seed-set``, `admbench.train.seeds`).
"""

from __future__ import annotations

import errno
import logging
import shutil
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, TypeVar

from admbench.errors import AdmbenchError
from admbench.ownership import MARKER, check_replaceable, read_marker, write_marker
from admbench.store.lock import LOCK_FILE, StoreLock

log = logging.getLogger(__name__)

#: Ownership marker kind of a training run folder.
RUN = "run"
#: Ownership marker kind of a folder of runs, one per seed (`admbench.train.seeds`).
SEED_SET = "seed-set"

T = TypeVar("T")


class RunFolderError(AdmbenchError):
    """A run folder that cannot be used as asked (held by another writer, not empty, not a run, not writable)."""


def folder_lock(path: Path, kind: str = RUN) -> StoreLock:
    """The writer lock of a run folder (or a seed set): the stores' lock with this folder's words."""
    what = "seed set" if kind == SEED_SET else "run folder"
    return StoreLock(path, writer="training run", target=what, error=RunFolderError)


def unwritable(path: Path, exc: OSError, option: str = "--out") -> RunFolderError:
    """One line for a run folder that cannot be written (read-only file system, permissions, a file in the way)."""
    why = exc.strerror or type(exc).__name__
    if exc.errno in (errno.EROFS, errno.EACCES, errno.EPERM):
        advice = "it is not writable; choose another " + option
    elif exc.errno in (errno.ENOTDIR, errno.EEXIST):
        advice = "a file is in the way; choose another " + option
    else:
        advice = "choose another " + option
    where = f" ({exc.filename})" if exc.filename and str(exc.filename) != str(path) else ""
    return RunFolderError(f"{path}: cannot write the run folder: {why}{where}; {advice}")


def contents(path: Path) -> list[Path]:
    """What a folder holds besides its lock file (a stale lock alone is an empty folder)."""
    if not path.is_dir():
        return []
    return [p for p in path.iterdir() if p.name != LOCK_FILE]


def has_checkpoint(path: Path) -> bool:
    return (Path(path) / "checkpoints" / "latest").is_file()


class RunFolder:
    """Prepare ``path`` for a run and hold its lock until `release` (or the end of a ``with`` block).

    ``resume``: continue the checkpointed run in it; ``overwrite``: clear it first (only an admbench
    folder of ``kind``, holding none of ``inputs``). Neither: the folder must be new or empty.
    ``enabled`` False (DDP ranks other than 0) makes every step a no-op.
    """

    def __init__(self, path: str | Path, *, resume: bool = False, overwrite: bool = False,
                 inputs: Iterable[str | Path | None] = (), kind: str = RUN, enabled: bool = True,
                 marker_info: dict[str, Any] | None = None):
        if resume and overwrite:
            raise RunFolderError("--resume and --overwrite exclude each other: resume continues the run, "
                                 "overwrite replaces it")
        self.path = Path(path)
        self.resume, self.overwrite, self.kind, self.enabled = resume, overwrite, kind, enabled
        self.inputs = [Path(p) for p in inputs if p is not None]
        self.marker_info = marker_info or {}
        self.lock = folder_lock(self.path, kind)
        self.cleared = False
        self.prepared = False
        self.fresh = False
        self.existed = False

    # -- the steps -------------------------------------------------------------------------------------
    def prepare(self) -> RunFolder:
        """Check, lock, clear (``overwrite``) and mark the folder; raises `RunFolderError` saying why not."""
        if not self.enabled or self.prepared:
            return self
        path = self.path
        if path.is_symlink() and self.overwrite:
            check_replaceable(path, self.kind, self.inputs)  # refuses links, in its words
        if path.exists() and not path.is_dir():
            raise RunFolderError(f"{path}: is a file, not a run folder; choose another --out")
        self.lock.check_free()  # a live writer: one line naming it, before anything else
        if not self.resume and contents(path) and not self.overwrite:
            raise RunFolderError(self._not_empty_message())
        self.existed = path.exists()
        if self.overwrite and contents(path):
            check_replaceable(path, self.kind, self.inputs)  # not ours, or an input: refused, nothing deleted
        if self.resume:
            self._check_resumable()
        try:
            self.lock.acquire()
        except OSError as exc:
            raise unwritable(path, exc) from None
        try:
            if self.lock.notice:
                log.warning("%s", self.lock.notice)
            if self.overwrite and contents(path):
                for item in contents(path):
                    if item.is_dir() and not item.is_symlink():
                        shutil.rmtree(item)
                    else:
                        item.unlink()
                self.cleared = True
                log.warning("%s: cleared the previous %s (--overwrite)", path, self.kind.replace("-", " "))
            if read_marker(path) is None:  # a fresh folder; or one written before markers existed (--resume)
                write_marker(path, self.kind, **self.marker_info)
        except OSError as exc:
            self.release()
            raise unwritable(path, exc) from None
        except BaseException:
            self.release()
            raise
        self.prepared = True
        self.fresh = not self.resume   # empty, absent or cleared: everything in it from here on is this run's
        return self

    def abandon_unstarted(self) -> bool:
        """Remove what a fresh run wrote when it stops before its first checkpoint (a missing store, 0 windows,
        Ctrl-C in the first epoch), so that the same command starts again; returns whether it did. A resumed run,
        or one with a checkpoint, is kept as it is."""
        if not (self.enabled and self.prepared and self.fresh) or has_checkpoint(self.path):
            return False
        for item in contents(self.path):
            if item.is_dir() and not item.is_symlink():
                shutil.rmtree(item)
            else:
                item.unlink()
        self.lock.release()
        if not self.existed:
            try:
                self.path.rmdir()
            except OSError:
                pass
        return True

    def release(self) -> None:
        if self.enabled:
            self.lock.release()

    def __enter__(self) -> RunFolder:
        return self.prepare()

    def __exit__(self, *exc: Any) -> None:
        self.release()

    # -- messages --------------------------------------------------------------------------------------
    def _not_empty_message(self) -> str:
        marker = read_marker(self.path)
        kind = marker["admbench_output"] if marker else None
        if self.kind == RUN and kind == SEED_SET:
            return (f"{self.path}: is a seed set (one run per seed); pass the same --seeds with --resume to "
                    "continue it, --overwrite --seeds to replace it, or choose another --out")
        if kind == self.kind:
            what = "a run" if self.kind == RUN else "a seed set"
            return (f"{self.path}: already holds {what}; pass --resume to continue it or --overwrite to replace it "
                    "(or choose another --out)")
        if kind is None and self.kind == RUN and has_checkpoint(self.path):
            return (f"{self.path}: already holds a run; pass --resume to continue it or choose another --out (it has "
                    "no admbench_output.json marker, so --overwrite does not delete it)")
        return (f"{self.path}: the folder exists and is not empty; choose another --out (--overwrite replaces only "
                "an admbench run folder)")

    def _check_resumable(self) -> None:
        if self.kind != RUN:
            return
        marker = read_marker(self.path)
        kind = marker["admbench_output"] if marker else None
        if kind not in (None, RUN, SEED_SET):  # resumed, it would stay marked (and replaceable) as that
            raise RunFolderError(f"{self.path / MARKER}: marks the folder an admbench {kind!r} output, not a run; "
                                 "--resume continues only a run folder (choose another --out)")
        if has_checkpoint(self.path) and kind != SEED_SET:
            return
        if kind == SEED_SET:
            raise RunFolderError(f"{self.path}: is a seed set (one run per seed), not a run; pass the same --seeds "
                                 "with --resume to continue it")
        if kind == RUN:
            raise RunFolderError(f"{self.path}: the run has no checkpoint yet (it stopped during its first epoch); "
                                 "start it again with --overwrite instead of --resume")
        raise RunFolderError(f"{self.path}: no run to resume here (no checkpoints/latest); train without --resume "
                             "into a new --out")


def on_rank0(fn: Callable[[], T], rank: int, world: int) -> T | None:
    """Run ``fn`` on rank 0 only; under DDP every other rank raises the same error when it failed there.

    Without this a refusal on rank 0 (folder not empty, lock held) would leave the other ranks waiting
    for it at their first collective forever.
    """
    if world == 1:
        return fn()
    import torch.distributed as dist

    result, error, message = None, None, [None]
    if rank == 0:
        try:
            result = fn()
        except BaseException as exc:  # noqa: BLE001 - re-raised below, after the others were told
            error = exc
            message = [str(exc) or type(exc).__name__]
    dist.broadcast_object_list(message, src=0)
    if error is not None:
        raise error
    if message[0] is not None:
        raise RunFolderError(f"rank 0 refused the run folder: {message[0]}")
    return result
