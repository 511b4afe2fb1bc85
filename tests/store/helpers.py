"""A small in-memory SequenceSource for store and pipeline tests."""

from __future__ import annotations

import os
import signal
import time

import numpy as np

from admbench.errors import InputError
from admbench.geometry.se3 import make_pose
from admbench.preprocess.readers.base import DatasetSpec, RawFrame


class ToySource:
    """Frames of a ring of random points around a straight drive.

    `bad` frames raise InputError whatever is read; `bad_lidar` frames only when the scan is read (as a
    reader does for a broken .bin); `near` frames hold only points closer than 0.3 m; with `log`, every
    frame read appends a line "<name> <k>" to that file; with `die_once=(k, marker)` the process reading
    frame k SIGKILLs itself the first time (when `marker` does not exist yet), as a crashed worker.
    """

    def __init__(self, name: str, n: int, sensors=("lidar", "imu"), bad=(), delay: float = 0.0, seed: int = 0,
                 bad_lidar=(), near=(), log=None, die_once=None):
        self.name, self.n, self.sensors, self.bad, self.delay, self.seed = (name, n, tuple(sensors), set(bad), delay,
                                                                            seed)
        self.bad_lidar, self.near, self.log, self.die_once = set(bad_lidar), set(near), log, die_once

    def __len__(self) -> int:
        return self.n

    def attrs(self):
        return {"rate_hz": 10.0, "split": "train"}

    def frame(self, k: int) -> RawFrame:
        if self.delay:
            time.sleep(self.delay)
        if self.log:
            with open(self.log, "a") as fh:
                fh.write(f"{self.name} {k}\n")
        if self.die_once and k == self.die_once[0] and not os.path.exists(self.die_once[1]):
            open(self.die_once[1], "w").close()
            os.kill(os.getpid(), signal.SIGKILL)
        if k in self.bad:
            raise InputError("toy failure", path=f"toy/{k}.bin", frame=k)
        if k in self.bad_lidar and "lidar" in self.sensors:
            raise InputError("truncated scan", path=f"toy/{k}.bin", frame=k)
        rng = np.random.default_rng(self.seed * 1000 + k)
        az = rng.uniform(-np.pi, np.pi, 3000)
        el = rng.uniform(np.radians(-24), np.radians(2), 3000)
        rad = rng.uniform(0.05, 0.3, 3000) if k in self.near else rng.uniform(3, 30, 3000)
        pts = np.stack([rad * np.cos(el) * np.cos(az), rad * np.cos(el) * np.sin(az), rad * np.sin(el),
                        rng.uniform(0, 1, 3000)], axis=1).astype(np.float32)
        imu = rng.normal(size=(16, 6)).astype(np.float32)
        return RawFrame(index=k, time=0.1 * k, pose=make_pose(np.eye(3), np.array([k, 0.0, 0.0])),
                        points=pts if "lidar" in self.sensors else None,
                        rgb=rng.integers(0, 255, (40, 60, 3), dtype=np.uint8) if "rgb" in self.sensors else None,
                        imu=imu, imu_valid=k > 0)


def toy_spec(n: int = 10, **kw) -> DatasetSpec:
    return DatasetSpec(dataset="toy", sources=[ToySource("a", n, **kw), ToySource("b/c", 3, **kw)],
                       attrs={"params": {"toy": 1}, "source_root": "toy"})


SMALL = {"lidar": {"height": 16, "width": 64}, "rgb": {"height": 8, "width": 12}, "store": {"shard_frames": 4}}
