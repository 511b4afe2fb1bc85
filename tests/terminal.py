"""Start a command as a terminal's shell starts a foreground job, so that Ctrl-C can be tested; run one at a
pseudo-terminal (`at_a_terminal`), where progress bars draw.

A shell gives the job its own process group, the default SIGINT action and an unblocked SIGINT. A
test process need not have those itself (a test runner's worker may ignore or block SIGINT), and a
child inherits ignored signals and the signal mask across exec: Python would then never raise
KeyboardInterrupt in it, and the run would go on to the end.
"""

from __future__ import annotations

import os
import pty
import select
import signal
import subprocess
from pathlib import Path

#: What no command may print, at a terminal or through a pipe.
BAD_OUTPUT = ("Traceback", "--- Logging error ---", "unsupported format string")


def _as_a_terminal_job() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def start_job(cmd: list[str], **kwargs) -> subprocess.Popen:
    """Popen ``cmd`` in its own process group with SIGINT at its default and unblocked."""
    return subprocess.Popen(cmd, start_new_session=True, preexec_fn=_as_a_terminal_job, **kwargs)


def sigint_state() -> str:
    """This process's SIGINT handler and whether SIGINT is blocked in this thread (for failure messages)."""
    blocked = signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, [])
    return f"test process: SIGINT handler {signal.getsignal(signal.SIGINT)!r}, blocked {blocked}"


def at_a_terminal(cmd: list[str], cwd: Path, timeout: float = 600.0) -> tuple[int, str]:
    """Run ``cmd`` in ``cwd`` with stdin, stdout and stderr on a pseudo-terminal of 100 columns; its exit code and
    output (the command is killed after ``timeout`` s without output)."""
    main, child = pty.openpty()
    env = {**os.environ, "COLUMNS": "100", "LINES": "40", "TERM": "xterm-256color"}
    proc = subprocess.Popen(cmd, stdin=child, stdout=child, stderr=child, cwd=cwd, env=env, close_fds=True)
    os.close(child)
    chunks = []
    while True:
        ready, _, _ = select.select([main], [], [], timeout)
        if not ready:
            proc.kill()
            raise AssertionError(f"{cmd[3:5]}: no output for {timeout} s")
        try:
            data = os.read(main, 65536)
        except OSError:   # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(main)
    return proc.wait(timeout=60), b"".join(chunks).decode("utf-8", "replace")
