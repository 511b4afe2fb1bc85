"""Image dimensions from the file header, read before an image is decoded.

OpenCV decodes whatever size a header claims (a 20000x20000 PNG of a few megabytes takes over
a gigabyte to decode), and cannot report the size without decoding. `image_size` reads the
width and height from the first bytes of a PNG (IHDR), JPEG (the SOFn marker) or BMP header,
and through PIL's lazy open (header only) for other formats when PIL is installed; the readers
then refuse, with `check_image_size`, an image far beyond the size the dataset implies.
"""

from __future__ import annotations

import struct
from pathlib import Path

from admbench.errors import InputError

#: An image may be at most this many times the expected width or height (its calibration, its configuration).
MAX_FACTOR = 4
#: Refused whatever is expected: no camera of a driving dataset comes near 100 megapixels.
MAX_PIXELS = 100_000_000
#: Bytes of a JPEG searched for its frame header (EXIF thumbnails come before it).
_JPEG_SCAN = 1 << 20
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: JPEG start-of-frame markers (baseline, progressive, lossless, arithmetic); C4, C8, CC are not frames.
_SOF = {0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF}


def _png(head: bytes) -> tuple[int, int] | None:
    if len(head) < 24 or head[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", head[16:24])


def _jpeg(fh) -> tuple[int, int] | None:
    fh.seek(2)
    data = fh.read(_JPEG_SCAN)
    i = 0
    while i + 4 <= len(data):
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        if marker == 0xFF:  # fill byte
            i += 1
            continue
        if marker in (0x01, *range(0xD0, 0xD9)):  # markers without a length
            i += 2
            continue
        (length,) = struct.unpack(">H", data[i + 2:i + 4])
        if marker in _SOF:
            if i + 9 > len(data):
                return None
            height, width = struct.unpack(">HH", data[i + 5:i + 9])
            return width, height
        if marker == 0xDA or length < 2:  # start of scan before any frame header: malformed
            return None
        i += 2 + length
    return None


def _bmp(head: bytes) -> tuple[int, int] | None:
    if len(head) < 26:
        return None
    (header_size,) = struct.unpack("<I", head[14:18])
    if header_size == 12:  # OS/2 BITMAPCOREHEADER: 16-bit sizes
        width, height = struct.unpack("<HH", head[18:22])
    else:
        width, height = struct.unpack("<ii", head[18:26])
    return abs(width), abs(height)


def _pil(path: Path) -> tuple[int, int] | None:
    try:
        from PIL import Image
    except ImportError:
        return None
    try:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            saved, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None  # we judge the size ourselves
            try:
                with Image.open(path) as img:  # lazy: reads the header only
                    return tuple(int(v) for v in img.size)
            finally:
                Image.MAX_IMAGE_PIXELS = saved
    except Exception:  # noqa: BLE001 - not an image PIL knows: the decoder will say so
        return None


def image_size(path: str | Path) -> tuple[int, int] | None:
    """(width, height) from the header of a PNG, JPEG or BMP (any format PIL reads, if installed); None if unknown."""
    path = Path(path)
    with open(path, "rb") as fh:
        head = fh.read(32)
        if head.startswith(_PNG_SIGNATURE):
            return _png(head)
        if head.startswith(b"\xff\xd8"):
            return _jpeg(fh)
        if head.startswith(b"BM"):
            return _bmp(head)
    return _pil(path)


def check_image_size(path: str | Path, frame: int, expected: tuple[int, int] | None, source: str) -> None:
    """Refuse, before decoding, an image whose header is far beyond ``expected`` (width, height) from ``source``.

    "Far beyond": more than `MAX_FACTOR` times the expected width or height, or more than `MAX_PIXELS`
    pixels whatever is expected. An image whose header cannot be read is left to the decoder.
    """
    size = image_size(path)
    if size is None:
        return
    w, h = size
    if expected is not None and expected[0] > 0 and expected[1] > 0:
        ew, eh = expected
        if w > MAX_FACTOR * ew or h > MAX_FACTOR * eh:
            raise InputError(f"image header says {w}x{h} pixels, far beyond the {ew}x{eh} {source}; refused "
                             "before decoding", path=path, frame=frame)
    if w * h > MAX_PIXELS:
        raise InputError(f"image header says {w}x{h} pixels ({w * h / 1e6:.0f} Mpx), more than any camera of a "
                         f"driving dataset ({MAX_PIXELS / 1e6:.0f} Mpx); refused before decoding", path=path,
                         frame=frame)
