"""decode_image: JPEG/PNG bytes → RGB, and a message naming each way the bytes can be unusable."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handretarget.errors import InvalidImage
from handretarget.vision.images import decode_image


@pytest.fixture(scope="module")
def rgb() -> np.ndarray:
    """(48, 64, 3) uint8 RGB: red left half, blue right half, so a swapped channel order shows."""
    image = np.zeros((48, 64, 3), dtype=np.uint8)
    image[:, :32] = (220, 30, 10)
    image[:, 32:] = (10, 40, 200)
    return image


def _encode(rgb: np.ndarray, ext: str) -> bytes:
    ok, buf = cv2.imencode(ext, cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    assert ok
    return buf.tobytes()


def test_png_round_trips_exactly(rgb):
    out = decode_image(_encode(rgb, ".png"))
    assert out.shape == (48, 64, 3) and out.dtype == np.uint8
    np.testing.assert_array_equal(out, rgb)


def test_jpeg_round_trips_in_rgb_order(rgb):
    out = decode_image(_encode(rgb, ".jpg"))
    assert out.shape == (48, 64, 3) and out.dtype == np.uint8
    left, right = out[:, :28].reshape(-1, 3).mean(0), out[:, 36:].reshape(-1, 3).mean(0)
    np.testing.assert_allclose(left, (220, 30, 10), atol=6)  # lossy, away from the edge between the halves
    np.testing.assert_allclose(right, (10, 40, 200), atol=6)


@pytest.mark.parametrize(
    ("case", "message"),
    [
        ("text", "not a JPEG or PNG"),
        ("empty", "empty body"),
        ("truncated jpeg", "truncated JPEG"),
        ("truncated png", "could not be decoded"),
    ],
)
def test_unusable_bytes_name_the_problem(rgb, case, message):
    jpeg, png = _encode(rgb, ".jpg"), _encode(rgb, ".png")
    data = {
        "text": b"this is not an image",
        "empty": b"",
        "truncated jpeg": jpeg[: len(jpeg) // 2],
        "truncated png": png[: len(png) // 2],
    }[case]
    with pytest.raises(InvalidImage, match=message):
        decode_image(data)


@pytest.mark.parametrize("ext", [".png", ".jpg"])
def test_too_many_pixels_is_refused(rgb, ext):
    data = _encode(rgb, ext)  # 48 × 64 = 3072 pixels
    with pytest.raises(InvalidImage, match="larger than 3000 pixels"):
        decode_image(data, max_pixels=3000)
    assert decode_image(data, max_pixels=4000).shape == (48, 64, 3)


@pytest.mark.parametrize("ext", [".png", ".jpg"])
def test_an_image_at_the_limit_is_accepted(ext):
    image = np.full((50, 66, 3), 128, dtype=np.uint8)  # 3300 pixels, not a multiple of 8 on either side
    assert decode_image(_encode(image, ext), max_pixels=50 * 66).shape == (50, 66, 3)


def test_a_huge_png_is_refused_from_its_header():
    """12000 × 12000 would cost ~400 MB decoded; the IHDR size check refuses it before any decoding."""
    small = _encode(np.zeros((8, 8, 3), dtype=np.uint8), ".png")
    forged = small[:16] + (12000).to_bytes(4, "big") + (12000).to_bytes(4, "big") + small[24:]
    with pytest.raises(InvalidImage, match="12000×12000 is larger than"):
        decode_image(forged)


@pytest.mark.parametrize(
    ("min_side", "shape"), [(None, (720, 1280)), (360, (360, 640)), (180, (180, 320)), (361, (720, 1280))]
)
def test_jpeg_decodes_at_a_reduced_scale_keeping_min_side(min_side, shape):
    image = np.random.default_rng(0).integers(0, 255, (720, 1280, 3), dtype=np.uint8)
    assert decode_image(_encode(image, ".jpg"), min_side=min_side).shape[:2] == shape
    assert decode_image(_encode(image, ".png"), min_side=min_side).shape[:2] == (720, 1280)  # PNG: full size
