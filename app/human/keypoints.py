"""The boundary for human keypoints: validate once, in MediaPipe order, metres.

MediaPipe order: 0 wrist; thumb 1 CMC, 2 MCP, 3 IP, 4 tip; index 5–8; middle 9–12; ring 13–16;
little 17–20 (MCP, PIP, DIP, tip).
"""

from __future__ import annotations

import numpy as np

from handretarget.errors import InvalidInput

N_KEYPOINTS = 21
WRIST, THUMB_TIP, INDEX_MCP, INDEX_TIP, MIDDLE_MCP, MIDDLE_TIP, RING_TIP, LITTLE_MCP, LITTLE_TIP = (
    0, 4, 5, 8, 9, 12, 16, 17, 20,
)
FINGERTIPS = (THUMB_TIP, INDEX_TIP, MIDDLE_TIP, RING_TIP, LITTLE_TIP)
# Keypoint names, MediaPipe order; configs may name a keypoint by these, by MediaPipe's own names
# (INDEX_FINGER_PIP, PINKY_TIP, ..., any case) or by its index.
KEYPOINT_NAMES: tuple[str, ...] = (
    "wrist",
    *(f"thumb_{j}" for j in ("cmc", "mcp", "ip", "tip")),
    *(f"{f}_{j}" for f in ("index", "middle", "ring", "little") for j in ("mcp", "pip", "dip", "tip")),
)
# MediaPipe's hand skeleton: (from, to) keypoint pairs
BONES: tuple[tuple[int, int], ...] = (
    (0, 1), (1, 2), (2, 3), (3, 4), (0, 5), (5, 6), (6, 7), (7, 8), (5, 9), (9, 10), (10, 11), (11, 12),
    (9, 13), (13, 14), (14, 15), (15, 16), (13, 17), (0, 17), (17, 18), (18, 19), (19, 20),
)  # fmt: skip
_MEDIAPIPE_FINGERS = {"index": "index_finger", "middle": "middle_finger", "ring": "ring_finger", "little": "pinky"}
_INDEX_OF = {name: i for i, name in enumerate(KEYPOINT_NAMES)} | {
    name.replace(f + "_", mp + "_", 1): i
    for i, name in enumerate(KEYPOINT_NAMES)
    for f, mp in _MEDIAPIPE_FINGERS.items()
    if name.startswith(f + "_")
}


def keypoint_index(name: str | int) -> int:
    """A keypoint's index from its name (``thumb_tip``, ``index_pip``, MediaPipe's ``INDEX_FINGER_PIP``) or
    its index 0–20; ValueError naming the valid names otherwise."""
    if isinstance(name, bool):
        raise ValueError(f"keypoint {name!r}: expected a name or an index 0..{N_KEYPOINTS - 1}")
    if isinstance(name, int):
        if not 0 <= name < N_KEYPOINTS:
            raise ValueError(f"keypoint index {name} is outside 0..{N_KEYPOINTS - 1}")
        return name
    index = _INDEX_OF.get(str(name).lower())
    if index is None:
        raise ValueError(f"keypoint {name!r}: not one of {list(KEYPOINT_NAMES)} (or MediaPipe's names, or 0..20)")
    return index


# A typical adult wrist→middle-MCP length (m); image landmarks are scaled to it (see image_to_metric).
REFERENCE_PALM_LENGTH = 0.095


def as_keypoints(x, name: str = "keypoints") -> tuple[np.ndarray, bool]:
    """Return ``(p (T, 21, 3) float64, single)``; ``single`` is True when the input was one (21, 3) hand."""
    try:
        p = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"{name}: not a numeric array ({exc})") from exc
    single = p.ndim == 2
    if single:
        p = p[None]
    if p.ndim != 3 or p.shape[-1] != 3:
        raise InvalidInput(f"{name}: expected shape (21, 3) or (T, 21, 3), got {tuple(np.shape(x))}")
    if p.shape[1] != N_KEYPOINTS:
        raise InvalidInput(f"{name}: expected {N_KEYPOINTS} keypoints per hand, got {p.shape[1]}")
    if p.shape[0] == 0:
        raise InvalidInput(f"{name}: no frames")
    bad = ~np.isfinite(p)
    if bad.any():
        t, k, _ = np.argwhere(bad)[0]
        raise InvalidInput(
            f"{name}: {int(bad.any(axis=(1, 2)).sum())} frame(s) hold NaN or inf (first: frame {t}, keypoint {k})"
        )
    return p, single


def image_to_metric(
    p_image: np.ndarray, image_size: tuple[int, int], palm_length: float = REFERENCE_PALM_LENGTH
) -> np.ndarray:
    """MediaPipe image landmarks (x, y in [0, 1], z relative) → metric points, one scale per frame.

    x and y are multiplied by the image width and height, z by the width (MediaPipe's convention), then the
    frame is scaled so that wrist→middle MCP measures ``palm_length`` metres. Absolute hand size is lost; the
    retargeting only needs proportions, and ``palm_length`` sets the overall size.
    p_image: (T, 21, 3). Returns (T, 21, 3) metres, camera axes (x right, y down).
    """
    width, height = image_size
    if not (width > 0 and height > 0):
        raise InvalidInput(f"image_size: width and height must be positive, got {image_size}")
    p_px = p_image * np.array([width, height, width], dtype=np.float64)
    palm = np.linalg.norm(p_px[:, MIDDLE_MCP] - p_px[:, WRIST], axis=-1)
    if (palm < 1e-9).any():
        raise InvalidInput("keypoints: wrist and middle MCP coincide; cannot scale image landmarks")
    return p_px * (palm_length / palm)[:, None, None]
