"""The end-of-run report of `admbench preprocess`: frames, invalid windows, gaps, bytes, time."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass
class SequenceSummary:
    name: str
    frames: int
    invalid_frames: dict[str, str]
    imu_invalid: int | None
    time_gaps: int
    counters: dict[str, float]
    sensor_invalid: dict[str, dict[str, str]] = field(default_factory=dict)  #: stream -> {frame: reason}


@dataclass
class PreprocessSummary:
    """Totals of one preprocessing run (the store's attrs keep the deterministic part)."""

    dataset: str
    store: str
    warnings: list[str] = field(default_factory=list)
    frames_this_run: int = 0
    resumed_frames: int = 0
    bytes_written: int = 0
    seconds: float = 0.0
    sequences: list[SequenceSummary] = field(default_factory=list)
    timing: dict[str, float] = field(default_factory=dict)  #: worker seconds per stage (read, transform, ...)

    def add_sequence(self, name: str, frames: int, invalid: dict[str, str], imu_invalid: int | None,
                     gaps: int, counters: dict[str, float], sensor_invalid: dict[str, dict[str, str]] | None = None
                     ) -> None:
        self.sequences.append(SequenceSummary(name, frames, invalid, imu_invalid, gaps, counters,
                                              dict(sensor_invalid or {})))
        empty = int(counters.get("lidar.empty_scans", 0))
        if empty:
            frames_list = [k for k, why in (sensor_invalid or {}).get("lidar", {}).items()
                           if why.startswith("no LiDAR")]
            self.warnings.append(f"{name}: {empty} LiDAR scan(s) with no point in the range filter, stored as "
                                 f"invalid LiDAR frames (frames {', '.join(frames_list[:10])}"
                                 f"{', ...' if len(frames_list) > 10 else ''})")

    @property
    def frames(self) -> int:
        return sum(s.frames for s in self.sequences)

    def counter(self, key: str) -> float:
        return sum(s.counters.get(key, 0.0) for s in self.sequences)

    def lidar_fractions(self) -> tuple[float, float] | None:
        """(filled pixels / image pixels, points kept / points read) over all LiDAR frames, or None."""
        pixels = self.counter("lidar.pixels")
        points = self.counter("lidar.points")
        if not pixels or not points:
            return None
        return self.counter("lidar.filled") / pixels, self.counter("lidar.filled") / points

    def totals_for_attrs(self) -> dict[str, Any]:
        imu = [s.imu_invalid for s in self.sequences if s.imu_invalid is not None]
        out: dict[str, Any] = {"frames": self.frames,
                               "invalid_frames": sum(len(s.invalid_frames) for s in self.sequences),
                               "invalid_sensor_frames": {st: sum(len(s.sensor_invalid.get(st, {}))
                                                                 for s in self.sequences)
                                                         for st in sorted({k for s in self.sequences
                                                                           for k in s.sensor_invalid})},
                               "empty_lidar_scans": int(self.counter("lidar.empty_scans")),
                               "imu_invalid_windows": sum(imu) if imu else None,
                               "time_gaps": sum(s.time_gaps for s in self.sequences), "warnings": self.warnings}
        fr = self.lidar_fractions()
        if fr is not None:
            out["lidar_filled_fraction"], out["lidar_points_kept_fraction"] = fr
        return out

    def format(self) -> str:
        """Human-readable report, one line per sequence then the totals."""
        lines = [f"store {self.store} ({self.dataset}) complete"]
        for s in self.sequences:
            imu = "no imu" if s.imu_invalid is None else f"{s.imu_invalid} invalid IMU windows"
            lines.append(f"  {s.name}: {s.frames} frames, {len(s.invalid_frames)} invalid frames, {imu}, "
                         f"{s.time_gaps} time gaps")
            for k, reason in list(s.invalid_frames.items())[:5]:
                lines.append(f"    invalid frame {k}: {reason}")
            for stream, frames in sorted(s.sensor_invalid.items()):
                lines.append(f"    {len(frames)} invalid {stream} frame(s) (time and pose kept)")
                for k, reason in list(frames.items())[:5]:
                    lines.append(f"      {stream} frame {k}: {reason}")
        fps = self.frames_this_run / self.seconds if self.seconds > 0 else float("nan")
        lines.append(f"frames: {self.frames} ({self.frames_this_run} this run, {self.resumed_frames} resumed); "
                     f"{self.bytes_written / 1e6:.1f} MB written ({self.bytes_written / max(self.frames, 1) / 1e3:.1f}"
                     f" kB/frame); {self.seconds:.1f} s ({fps:.1f} frames/s)")
        fr = self.lidar_fractions()
        if fr is not None:
            lines.append(f"lidar: {100 * fr[0]:.1f}% of pixels filled, {100 * fr[1]:.1f}% of points kept "
                         "(nearest point per pixel)")
        for w in self.warnings:
            lines.append(f"warning: {w}")
        return "\n".join(lines)
