"""Start a command as a terminal's shell starts a foreground job, so that Ctrl-C can be tested.

A shell gives the job its own process group, the default SIGINT action and an unblocked SIGINT. A
test process need not have those itself (a test runner's worker may ignore or block SIGINT), and a
child inherits ignored signals and the signal mask across exec: Python would then never raise
KeyboardInterrupt in it, and the run would go on to the end.
"""

from __future__ import annotations

import signal
import subprocess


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
