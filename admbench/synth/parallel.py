"""Frames of a sequence rendered by several processes; output never depends on the scheduling.

Each frame draws its noise from its own named seeded stream and writes its own files, so a frame's
bytes are the same whichever process renders it. The ray caster runs one thread per call and holds
the GIL, so processes (not threads) are what use the cores. Workers are fresh interpreters
(``python -m admbench.synth.parallel``): no fork of a process holding ray-caster or BLAS threads,
and, unlike multiprocessing's spawn, no re-import of the caller's main script, so a plain script
without an ``if __name__ == "__main__"`` guard can call the generators. Each worker gets one BLAS /
OpenMP thread and builds its own copy of the scene from the same seed.
"""

from __future__ import annotations

import json
import os
import pickle
import queue
import subprocess
import sys
import threading
from collections.abc import Callable
from pathlib import Path

from admbench import json_io
from admbench.atomic import write_text_atomic
from admbench.cpus import usable_cpus
from admbench.errors import InputError

MIN_FRAMES_PER_WORKER = 40
"""Below this many frames per process, starting one (about 2 s of imports) costs more than it saves."""
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def auto_workers(frames: int, workers: int | None) -> int:
    """``workers`` if given (>= 1), else one process per usable core, each with at least MIN_FRAMES_PER_WORKER
    frames."""
    if workers is not None:
        if int(workers) < 1:
            raise InputError(f"workers must be at least 1, got {workers}")
        return int(workers)
    return max(1, min(usable_cpus(), frames // MIN_FRAMES_PER_WORKER))


class WorkerProcesses:
    """Up to ``count`` frame workers kept for a whole run: each renders one job's frames after another.

    Starting a worker (imports, about 1.5 s) once per run instead of once per sequence saves that much
    per sequence. Workers start on first use; every message a worker sends arrives, tagged with its
    index, in one inbox.
    """

    def __init__(self, count: int):
        self.count = int(count)
        self._children: list[subprocess.Popen] = []
        self.inbox: queue.Queue = queue.Queue()

    def start(self, n: int) -> None:
        """Have at least min(n, count) workers running."""
        env = dict(os.environ, ADMBENCH_RAYCAST_THREADS="1", **{k: "1" for k in _THREAD_VARS})
        root = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = os.pathsep.join([root] + [p for p in [os.environ.get("PYTHONPATH")] if p])
        while len(self._children) < min(n, self.count):
            child = subprocess.Popen([sys.executable, "-m", "admbench.synth.parallel"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, env=env)
            threading.Thread(target=_drain, args=(len(self._children), child, self.inbox), daemon=True).start()
            self._children.append(child)

    def send(self, i: int, message) -> None:
        try:
            pickle.dump(message, self._children[i].stdin)
            self._children[i].stdin.flush()
        except BrokenPipeError:   # the worker failed; its message is in the inbox
            pass

    def close(self, failed: bool = False) -> None:
        for child in self._children:
            if failed:
                child.kill()
            elif child.stdin and not child.stdin.closed:
                try:
                    child.stdin.close()
                except BrokenPipeError:
                    pass
            child.wait()
        self._children = []

    def __enter__(self) -> WorkerProcesses:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.close(failed=exc_type is not None)


class FramePool:
    """Calls ``factory(job)(k)`` for the frames 0..frames-1 still to do, here or in ``workers`` worker processes.

    With ``markers`` (a folder), a frame whose marker exists is done: its recorded result is used and it is
    not rendered again; each newly finished frame gets a marker, written after all its files, so a resumed
    run re-renders exactly the frames that may be incomplete. Worker w renders every workers-th frame to do
    (no workers start when nothing is left). ``processes`` (a WorkerProcesses) lends running workers across
    pools; without it the pool starts and stops its own. Create the pool before other per-sequence work so
    the workers build the scene meanwhile; ``map`` returns the per-frame results (JSON values) in frame order.
    """

    def __init__(self, factory: Callable, job, workers: int, frames: int, markers: Path | None = None,
                 processes: WorkerProcesses | None = None):
        self._factory, self._job, self._children, self._markers = factory, job, [], markers
        self._results: list = [None] * frames
        self._pending = []
        self._processes, self._own = processes, processes is None
        if markers is not None:
            markers.mkdir(parents=True, exist_ok=True)
        for k in range(frames):
            marker = None if markers is None else markers / f"{k}.json"
            if marker is not None and marker.is_file():
                self._results[k] = json.loads(marker.read_text())
            else:
                self._pending.append(k)
        workers = min(workers, len(self._pending))
        if processes is not None:
            workers = min(workers, processes.count)
        if workers > 1:
            if self._processes is None:
                self._processes = WorkerProcesses(workers)
            self._processes.start(workers)
            self._children = list(range(workers))
            for i in self._children:
                self._processes.send(i, (factory, job))

    def map(self, progress: Callable[[int], None] | None = None) -> list:
        """Render the frames to do; ``progress(done)`` counts finished frames, those done before included."""
        results, pending = self._results, self._pending
        frames = len(results)
        done = frames - len(pending)
        if progress is not None and done:
            progress(done)

        def finished(k: int, value) -> None:
            nonlocal done
            results[k] = value
            if self._markers is not None:
                write_text_atomic(self._markers / f"{k}.json", json_io.dumps(value))
            done += 1
            if progress is not None:
                progress(done)

        if not self._children:
            if pending:
                writer = self._factory(self._job)
                for k in pending:
                    finished(k, writer(k))
            return results
        n = len(self._children)
        for w in self._children:
            self._processes.send(w, pending[w::n])
        working = set(self._children)
        while working:
            w, (status, k, value) = self._processes.inbox.get()
            if status == "end":
                working.discard(w)
            elif status != "ok":
                raise value
            else:
                finished(k, value)
        return results

    def close(self, failed: bool = False) -> None:
        if self._processes is not None and (self._own or failed):
            self._processes.close(failed)
        self._children = []

    def __enter__(self) -> FramePool:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.close(failed=exc_type is not None)


def _drain(index: int, child: subprocess.Popen, inbox: queue.Queue) -> None:
    """Forward a worker's (status, frame, value) messages; a worker that dies with an error status is an error."""
    try:
        while True:
            inbox.put((index, pickle.load(child.stdout)))
    except EOFError:
        code = child.wait()
        if code != 0:
            inbox.put((index, ("error", -1, RuntimeError(f"frame worker exited with status {code}"))))
    except Exception as e:  # noqa: BLE001 - a broken pipe must reach the waiting parent, not die in this thread
        inbox.put((index, ("error", -1, e)))


def _child() -> None:
    """Worker main: for each job, read (factory, job), build the writer, read the frame list, send one
    message per frame and an "end"; stop when the parent closes the pipe.

    Ctrl-C reaches the whole process group; the parent handles it (it kills the workers and reports the
    interruption once), so a worker ignores SIGINT instead of printing its own traceback.
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)   # anything a library prints goes to stderr, not into the result pipe
    inp = sys.stdin.buffer
    while True:
        try:
            factory, job = pickle.load(inp)
            writer = factory(job)
            frames = pickle.load(inp)
        except EOFError:   # the parent is done (or failed before sending the frames)
            return
        except Exception as e:  # noqa: BLE001 - reported to the parent, which raises it
            _send(out, ("error", -1, e))
            sys.exit(1)
        for k in frames:
            try:
                _send(out, ("ok", k, writer(k)))
            except Exception as e:  # noqa: BLE001
                _send(out, ("error", k, e))
                sys.exit(1)
        del writer
        _send(out, ("end", -1, None))


def _send(out, message) -> None:
    try:
        data = pickle.dumps(message)
    except Exception:  # noqa: BLE001 - an exception that cannot be pickled is sent as text
        data = pickle.dumps((message[0], message[1], RuntimeError(repr(message[2]))))
    out.write(data)
    out.flush()


if __name__ == "__main__":
    _child()
