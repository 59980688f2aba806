"""A video file read frame by frame with cv2, as fast as it decodes (``camera.Camera`` paces a file as a live
source instead)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from app.errors import InvalidInput


def open_video(path: str | Path) -> tuple[cv2.VideoCapture, float, int]:
    """(capture, fps (0 when unknown), frame count as the container states it, or 0)."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInput(f"{path}: no such file")
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise InvalidInput(f"{path}: not a readable video")
    return cap, float(cap.get(cv2.CAP_PROP_FPS) or 0.0), int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)


def read_frames(cap: cv2.VideoCapture, max_frames: int | None) -> Iterator[np.ndarray]:
    """(H, W, 3) uint8 RGB frames until the video ends or ``max_frames`` have been read."""
    n = 0
    while max_frames is None or n < max_frames:
        ok, bgr = cap.read()
        if not ok:
            return
        n += 1
        yield cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
