"""A video file read frame by frame with cv2, as fast as it decodes (``camera.Camera`` paces a file as a live
source instead)."""

from __future__ import annotations

import queue
import threading
from collections.abc import Generator
from pathlib import Path

import cv2
import numpy as np

from handretarget.errors import InvalidInput

READ_AHEAD = 4  # frames decoded ahead of the consumer: enough to hide a slow decode, a few MB of memory
_POLL_S = 0.05  # how often a reader blocked on a full queue looks whether it was told to stop
_END = object()


def open_video(path: str | Path) -> tuple[cv2.VideoCapture, float, int]:
    """(capture, fps (0 when unknown), frame count as the container states it, or 0)."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInput(f"{path}: no such file")
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise InvalidInput(f"{path}: not a readable video")
    return cap, float(cap.get(cv2.CAP_PROP_FPS) or 0.0), int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)


def read_frames(
    cap: cv2.VideoCapture, max_frames: int | None, ahead: int = READ_AHEAD
) -> Generator[np.ndarray, None, None]:
    """(H, W, 3) uint8 RGB frames until the video ends or ``max_frames`` have been read.

    A thread reads and converts up to ``ahead`` frames ahead, so decoding overlaps whatever the caller does with
    each frame; an error in it is raised here. The thread starts at the first frame asked for and has ended
    when the generator is closed, so close it before ``cap.release()`` (``contextlib.closing``): OpenCV does
    not allow a read and a release at once.
    """
    if ahead < 1:
        raise InvalidInput(f"ahead: must be at least 1 frame, got {ahead}")
    frames: queue.Queue = queue.Queue(maxsize=ahead)
    stop = threading.Event()
    reader = threading.Thread(target=_read, args=(cap, max_frames, frames, stop), name="read_frames", daemon=True)
    reader.start()
    try:
        while (item := frames.get()) is not _END:
            if isinstance(item, BaseException):  # the reader's error
                raise item
            yield item
    finally:
        stop.set()
        reader.join()


def _read(cap: cv2.VideoCapture, max_frames: int | None, frames: queue.Queue, stop: threading.Event) -> None:
    n = 0
    try:
        while not stop.is_set() and (max_frames is None or n < max_frames):
            ok, bgr = cap.read()
            if not ok:
                break
            n += 1
            if not _put(frames, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), stop):
                return
    except BaseException as exc:  # handed to the consumer, which raises it
        _put(frames, exc, stop)
        return
    _put(frames, _END, stop)


def _put(frames: queue.Queue, item, stop: threading.Event) -> bool:
    """Put ``item``, waiting for room until told to stop; False when stopped first."""
    while not stop.is_set():
        try:
            frames.put(item, timeout=_POLL_S)
            return True
        except queue.Full:
            pass
    return False
