"""A live frame source: a camera device index, a stream URL, or a video file standing in for a camera.

A file is paced at its own frame rate (each frame is handed out no earlier than its time in the video), so a
loop fed from it sees frames when a camera would deliver them; a device or a stream paces itself.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from handretarget.errors import InvalidInput


class Camera:
    """``source``: ``"0"`` (a device index), ``"rtsp://…"``/``"http://…"`` (a stream), or a video file path."""

    def __init__(self, source: str):
        self.source = source
        target: int | str
        if source.isdigit():
            self.kind, target = "device", int(source)
        elif "://" in source:
            self.kind, target = "stream", source
        else:
            if not Path(source).is_file():
                raise InvalidInput(f"camera {source!r}: no such file, and not a device index or a stream URL")
            self.kind, target = "file", source
        self._cap = cv2.VideoCapture(target)
        if not self._cap.isOpened():
            self._cap.release()
            raise InvalidInput(f"camera {source!r}: cannot be opened as a {self.kind}")
        self.fps = float(self._cap.get(cv2.CAP_PROP_FPS) or 0.0)  # 0 when the source does not say

    def frames(self, max_frames: int | None = None) -> Iterator[np.ndarray]:
        """(H, W, 3) uint8 RGB frames until the source ends or ``max_frames`` have been read."""
        paced = self.kind == "file" and self.fps > 0
        start = time.perf_counter()
        n = 0
        while max_frames is None or n < max_frames:
            if paced:  # behind schedule (a slow solve): no sleep, and no frame dropped either
                time.sleep(max(0.0, start + n / self.fps - time.perf_counter()))
            ok, bgr = self._cap.read()
            if not ok:
                return
            n += 1
            yield cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)

    def close(self) -> None:
        self._cap.release()

    def __enter__(self) -> Camera:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
