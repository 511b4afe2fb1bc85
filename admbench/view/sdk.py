"""The one place rerun is imported: a clear error when it is missing, and the calls that changed across versions.

rerun-sdk is optional; without it `admbench view` says which pip command installs it. Versions from 0.20 on
are accepted, so the few calls whose names moved (`set_time`, `Scalars`) go through here.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

from admbench.errors import AdmbenchError

#: The oldest rerun-sdk the viewer is written for (also the `view` extra's pin).
MINIMUM = "0.20"


class ViewerError(AdmbenchError):
    """The viewer cannot run as asked (rerun-sdk missing, no display for --spawn, a bad output path)."""


def install_command() -> str:
    """The pip command that installs rerun-sdk into this interpreter's environment."""
    return f'{sys.executable} -m pip install "rerun-sdk>={MINIMUM}"'


def import_rerun():
    """The rerun module, or a ViewerError naming the pip command that installs it."""
    try:
        import rerun
    except ImportError:
        raise ViewerError(f"admbench view needs rerun-sdk, which is not installed; install it with: "
                          f"{install_command()}  (or pip install 'admbench[view]')") from None
    return rerun


def has_display() -> bool:
    """Whether a viewer window can open here (always assumed off Linux; on Linux an X or Wayland display)."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class Recording:
    """A rerun recording stream with the version-dependent calls smoothed over."""

    def __init__(self, rr, stream):
        self.rr, self.stream = rr, stream
        self._scalar = getattr(rr, "Scalars", None) or rr.Scalar

    def at(self, frame: int, seconds: float | None = None) -> None:
        """Put what follows at `frame` (and at `time` = seconds, when given and finite)."""
        if hasattr(self.stream, "set_time"):
            self.stream.set_time("frame", sequence=int(frame))
            if seconds is not None and seconds == seconds:
                self.stream.set_time("time", duration=float(seconds))
        else:  # rerun < 0.23
            self.stream.set_time_sequence("frame", int(frame))
            if seconds is not None and seconds == seconds:
                self.stream.set_time_seconds("time", float(seconds))

    def log(self, path: str, item: Any, static: bool = False) -> None:
        self.stream.log(path, item, static=static)

    def scalar(self, path: str, value: float) -> None:
        """One value of a time series (skipped when not finite: frame 0 has no router weight)."""
        if value == value and abs(value) != float("inf"):
            self.stream.log(path, self._scalar(float(value)))

    def close(self) -> None:
        """Write everything out (the file is complete after this)."""
        self.stream.flush()
        if hasattr(self.stream, "disconnect"):
            self.stream.disconnect()


def open_recording(out: Path | None, spawn: bool, name: str) -> Recording:
    """A recording written to ``out`` (an .rrd file), sent to a spawned viewer, or both."""
    rr = import_rerun()
    if spawn and not has_display():
        raise ViewerError("--spawn needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set); write a file "
                          "with -o view.rrd and open it with `rerun view.rrd` where there is one")
    stream = rr.RecordingStream("admbench")
    if hasattr(stream, "send_recording_name"):
        stream.send_recording_name(name)
    if spawn and out is not None:
        if not hasattr(stream, "set_sinks"):
            raise ViewerError(f"--spawn with -o needs rerun-sdk 0.24 or later (installed: {rr.__version__}); "
                              "pass one of them")
        stream.spawn(connect=False)
        stream.set_sinks(rr.FileSink(str(out)), rr.GrpcSink())
    elif spawn:
        stream.spawn()
    else:
        stream.save(str(out))
    return Recording(rr, stream)
