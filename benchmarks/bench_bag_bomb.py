"""Peak memory of `preprocess rosbag` on an MCAP whose one zstd chunk inflates to 4 GiB, against a sound bag.

Run: .venv/bin/python benchmarks/bench_bag_bomb.py [--gib 4]
Each bag is preprocessed in its own child process; the figure is the child's peak resident memory
(`ru_maxrss`). Target: the bomb is refused with peak memory below 1 GB (rosbags alone would allocate the whole
claimed size). The sound bag, preprocessed in the same run, is the baseline.
"""

from __future__ import annotations

import argparse
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

CHILD = """
import resource, sys
from admbench.cli.main import main
code = main(["preprocess", "rosbag", sys.argv[1], "-o", sys.argv[2], "--gt-topic", "/gt", "--imu-topic", "/imu",
             "--no-progress", "-j", "1", "--lidar-height", "16", "--lidar-width", "64"])
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, code)
"""


def zstd_bomb(size: int) -> bytes:
    """One zstd frame of ``size`` zero bytes, compressed in pieces (never held inflated)."""
    import io

    import zstandard

    sink = io.BytesIO()
    with zstandard.ZstdCompressor(level=3).stream_writer(sink, size=size, closefd=False) as w:
        piece = bytes(64 << 20)
        for _ in range(size // len(piece)):
            w.write(piece)
        w.write(bytes(size % len(piece)))
    return sink.getvalue()


def bomb_mcap(path: Path, size: int) -> None:
    data = path.read_bytes()
    pos = 8
    while True:
        op, length = struct.unpack_from("<BQ", data, pos)
        if op == 0x06:
            break
        pos += 9 + length
    start, end = struct.unpack_from("<QQ", data, pos + 9)
    frame = zstd_bomb(size)
    body = struct.pack("<QQQII", start, end, size, 0, 4) + b"zstd" + struct.pack("<Q", len(frame)) + frame
    path.write_bytes(data[:pos] + struct.pack("<BQ", 0x06, len(body)) + body + data[pos + 9 + length:])


def run(bag: Path, out: Path) -> tuple[float, int, float]:
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", CHILD, str(bag), str(out)], capture_output=True, text=True,
                          cwd=REPO)
    rss_kib, code = proc.stdout.split()[-2:]
    return int(rss_kib) / 2**20, int(code), time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gib", type=float, default=4.0, help="what the bomb's chunk inflates to")
    args = parser.parse_args()
    from admbench.cli.main import main as admbench
    from admbench.synth.rosbag_writer import write_kitti_bags

    tmp = Path(tempfile.mkdtemp(prefix="admbench-bomb-"))
    try:
        assert admbench(["synth", "kitti", str(tmp / "raw"), "-s", "05", "--frames", "4", "--image-size", "64x20",
                         "--lidar-beams", "8", "--lidar-columns", "128", "--workers", "1", "--no-progress"]) == 0
        sound = write_kitti_bags(tmp / "raw/odometry/dataset", tmp / "raw/raw", tmp / "sound", "rosbag2-mcap")[0]
        bomb = write_kitti_bags(tmp / "raw/odometry/dataset", tmp / "raw/raw", tmp / "bomb", "rosbag2-mcap")[0]
        (f,) = bomb.glob("*.mcap")
        bomb_mcap(f, int(args.gib * 2**30))
        base_gib, base_code, base_s = run(sound, tmp / "sound.zarr")
        gib, code, s = run(bomb, tmp / "bomb.zarr")
        print(f"bag file of the bomb: {f.stat().st_size / 2**20:.2f} MiB, its chunk inflates to {args.gib:g} GiB")
        print(f"sound bag: exit {base_code}, peak {base_gib * 1024:.0f} MiB, {base_s:.1f} s")
        print(f"bomb:      exit {code}, peak {gib * 1024:.0f} MiB, {s:.1f} s  ({gib / base_gib:.2f}x the sound bag)")
        print("target: refused (exit 2) with peak below 1 GB:", "met" if code == 2 and gib * 2**30 < 1e9 else "NOT met")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
