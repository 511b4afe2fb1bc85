"""Images whose header claims a size far beyond the dataset's camera are refused before decoding, naming file,
frame and both sizes; they are never stored as valid frames."""

from __future__ import annotations

import json
import struct
import zlib

import cv2
import numpy as np
import pytest

from admbench.cli.main import main
from admbench.preprocess.readers.image_header import image_size
from admbench.store import open_store

KITTI = ["--frames", "3", "--seed", "7", "--image-size", "64x20", "--lidar-beams", "8", "--lidar-columns", "64",
         "--workers", "1", "--no-progress"]
STORE = ["--no-progress", "-j", "1", "--lidar-height", "8", "--lidar-width", "64", "--rgb-height", "8",
         "--rgb-width", "16"]


def big_png(path, width: int, height: int) -> None:
    """A valid, all-black PNG of ``width`` x ``height`` written row by row (never held in memory decoded)."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    comp, row = zlib.compressobj(1), b"\0" * (1 + 3 * width)
    idat = b"".join(comp.compress(row) for _ in range(height)) + comp.flush()
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
                     + chunk(b"IDAT", idat) + chunk(b"IEND", b""))


def header_only_png(path, width: int, height: int) -> None:
    """IHDR of a huge image and a token IDAT: what a decompression bomb looks like to a header reader."""
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + b"IHDR" + ihdr +
                     struct.pack(">I", zlib.crc32(b"IHDR" + ihdr)) + struct.pack(">I", 0) + b"IEND" +
                     struct.pack(">I", zlib.crc32(b"IEND")))


@pytest.mark.parametrize("ext, flags", [(".png", []), (".jpg", []), (".jpg", [cv2.IMWRITE_JPEG_PROGRESSIVE, 1]),
                                        (".bmp", []), (".tiff", [])])
def test_header_sizes_match_the_decoded_image(tmp_path, ext, flags):
    img = np.random.default_rng(0).integers(0, 255, (37, 53, 3), dtype=np.uint8)
    path = tmp_path / f"a{ext}"
    assert cv2.imwrite(str(path), img, flags)
    assert image_size(path) == (53, 37)
    header_only_png(tmp_path / "bomb.png", 20000, 20000)
    assert image_size(tmp_path / "bomb.png") == (20000, 20000)


@pytest.fixture()
def kitti(tmp_path):
    root = tmp_path / "synth"
    assert main(["synth", "kitti", "-o", str(root), *KITTI]) == 0
    return root


def _preprocess(root, out, *extra):
    return main(["preprocess", "kitti", str(root / "odometry" / "dataset"), "--raw", str(root / "raw"), "-o", str(out),
                 *STORE, *extra])


def test_kitti_image_far_beyond_the_calibration_is_refused(kitti, tmp_path, capsys):
    png = kitti / "odometry" / "dataset" / "sequences" / "00" / "image_2" / "000001.png"
    big_png(png, 2000, 2000)  # decodes fine (12 MB): only the header check stops it
    out = tmp_path / "s.zarr"
    assert _preprocess(kitti, out) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert f"{png}, frame 1: image header says 2000x2000 pixels, far beyond the 63x20" in err, err
    assert "refused before decoding" in err
    meta = out / "zarr.json"
    assert not meta.exists() or json.loads(meta.read_text())["attributes"]["complete"] is False


def test_with_skip_bad_frames_the_frame_is_stored_invalid_never_valid(kitti, tmp_path, capsys):
    png = kitti / "odometry" / "dataset" / "sequences" / "00" / "image_2" / "000002.png"
    header_only_png(png, 20000, 20000)
    out = tmp_path / "s.zarr"
    assert _preprocess(kitti, out, "--skip-bad-frames") == 0
    store = open_store(out)
    assert store.read("00", "rgb_valid").tolist() == [True, True, False]
    reasons = store["00"].attrs["invalid_sensor_frames"]["rgb"]
    assert "20000x20000" in reasons["2"] and "far beyond" in reasons["2"]


def test_carla_image_far_beyond_the_configured_camera_is_refused(tmp_path, capsys):
    root = tmp_path / "carla"
    assert main(["synth", "carla-loc", "-o", str(root), "--frames", "3", "--camera-size", "32x24",
                 "--lidar-channels", "8", "--lidar-points-per-second", "10240", "--weather", "ClearNoon",
                 "--dynamics", "static", "--workers", "1", "--no-progress"]) == 0
    images = sorted((root / "Town01" / "ClearNoon" / "static" / "stereo_l").iterdir())
    big_png(images[1], 1000, 1000)
    assert main(["preprocess", "carla-loc", str(root), "-o", str(tmp_path / "c.zarr"), "--sensors", "lidar,rgb,imu",
                 "--no-progress", "-j", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    error = [line for line in err if line.startswith("error: ")]
    assert len(error) == 1 and "Traceback" not in "\n".join(err), err
    assert f"{images[1]}, frame 1: image header says 1000x1000 pixels, far beyond the 32x24" in error[0], err
