"""Encoded image bytes → RGB arrays, with the size limits a service needs."""

from __future__ import annotations

import struct

import cv2
import numpy as np

from handretarget.errors import InvalidImage

MAX_PIXELS = 4096 * 4096  # larger frames are refused before decoding the pixels


def declared_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from a PNG or JPEG header without decoding, or None when not found.

    Checked before decoding: a few kilobytes of PNG can declare gigapixels, and OpenCV inflates a PNG whole
    even when asked for a reduced image.
    """
    if data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) >= 24 and data[12:16] == b"IHDR":
        return struct.unpack(">II", data[16:24])
    if data[:2] != b"\xff\xd8":
        return None
    i = 2
    while i + 9 <= len(data):
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        if marker == 0xFF:  # fill byte
            i += 1
            continue
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:  # markers without a length
            i += 2
            continue
        (length,) = struct.unpack(">H", data[i + 2 : i + 4])
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):  # a start-of-frame segment
            height, width = struct.unpack(">HH", data[i + 5 : i + 9])
            return width, height
        i += 2 + length
    return None


_REDUCED = {2: cv2.IMREAD_REDUCED_COLOR_2, 4: cv2.IMREAD_REDUCED_COLOR_4, 8: cv2.IMREAD_REDUCED_COLOR_8}


def decode_image(data: bytes, max_pixels: int = MAX_PIXELS, min_side: int | None = None) -> np.ndarray:
    """JPEG or PNG bytes → (H, W, 3) uint8 RGB; InvalidImage for anything else, truncated data or too many pixels.

    ``min_side``: a JPEG is decoded at 1/2, 1/4 or 1/8 scale (libjpeg does this almost for free) as long as its
    shorter side stays ≥ min_side. A hand detector looks at a few hundred pixels anyway, and a reduced scale
    decodes in a fraction of the time (docs/benchmarks.md).
    """
    if not data:
        raise InvalidImage("image: empty body")
    if not (data[:3] == b"\xff\xd8\xff" or data[:8] == b"\x89PNG\r\n\x1a\n"):
        raise InvalidImage("image: not a JPEG or PNG (unrecognised first bytes)")
    if data[:3] == b"\xff\xd8\xff" and not data.rstrip(b"\x00").endswith(b"\xff\xd9"):
        raise InvalidImage("image: truncated JPEG (no end-of-image marker)")
    size = declared_size(data)
    if size is None:
        raise InvalidImage("image: could not be decoded (no size in its header: corrupt or truncated)")
    if size[0] * size[1] > max_pixels:
        raise InvalidImage(f"image: {size[0]}×{size[1]} is larger than {max_pixels} pixels")
    flag = cv2.IMREAD_COLOR
    if min_side and data[:2] == b"\xff\xd8":
        for factor in (8, 4, 2):
            if min(size) // factor >= min_side:
                flag = _REDUCED[factor]
                break
    try:
        bgr = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), flag)
    except cv2.error as exc:
        raise InvalidImage(f"image: could not be decoded ({exc.err or 'OpenCV error'})") from exc
    if bgr is None:
        raise InvalidImage("image: could not be decoded (corrupt or truncated)")
    if bgr.shape[0] * bgr.shape[1] > max_pixels:  # the header lied
        raise InvalidImage(f"image: {bgr.shape[1]}×{bgr.shape[0]} is larger than {max_pixels} pixels")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


JPEG_QUALITY = 90  # what a camera streaming to the server would typically send


def encode_jpeg(rgb: np.ndarray, quality: int = JPEG_QUALITY) -> bytes:
    """(H, W, 3) uint8 RGB → JPEG bytes, as a recording keeps a frame the command line read from a camera or
    video; InvalidImage if OpenCV cannot encode it."""
    ok, data = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise InvalidImage(f"an image of shape {rgb.shape} could not be encoded as JPEG")
    return data.tobytes()
