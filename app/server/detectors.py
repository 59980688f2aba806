"""Hand detectors for the service: a small pool for one-off images, a fresh tracking one per stream.

A MediaPipe graph serves one thread at a time and tracks one stream, so a stateless request borrows a
static-image detector from the pool, and a session or WebSocket owns a tracking one.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from handretarget.server.errors import DetectorUnavailable
from handretarget.vision.detector import HandDetector

log = logging.getLogger(__name__)

DetectorFactory = Callable[..., HandDetector]  # (static_image_mode=..., mirrored=...) → a new detector


class Detectors:
    def __init__(self, factory: DetectorFactory | None, pool_size: int = 2, reason: str = ""):
        self._factory = factory
        self._reason = reason or "no hand detector is configured"
        self._pool_size = pool_size
        self._idle: dict[bool, queue.LifoQueue[HandDetector]] = {False: queue.LifoQueue(), True: queue.LifoQueue()}
        self._made = {False: 0, True: 0}
        self._all: list[HandDetector] = []
        self._lock = threading.Lock()

    @property
    def available(self) -> bool:
        return self._factory is not None

    def new(self, *, static_image_mode: bool, mirrored: bool) -> HandDetector:
        if self._factory is None:
            raise DetectorUnavailable(f"images cannot be read: {self._reason}")
        try:
            return self._factory(static_image_mode=static_image_mode, mirrored=mirrored)
        except Exception as exc:  # a model that fails to load is the service's problem, not the request's
            log.exception("hand detector failed to start")
            raise DetectorUnavailable(f"the hand detector failed to start: {exc}") from exc

    def tracking(self, *, mirrored: bool) -> HandDetector:
        """A new detector that tracks between frames; the caller owns it and closes it."""
        return self.new(static_image_mode=False, mirrored=mirrored)

    @contextmanager
    def borrowed(self, *, mirrored: bool) -> Iterator[HandDetector]:
        """A static-image detector from the pool (blocks while all ``pool_size`` are busy)."""
        idle = self._idle[mirrored]
        detector = None
        with self._lock:
            if idle.empty() and self._made[mirrored] < self._pool_size:
                self._made[mirrored] += 1
                try:
                    detector = self.new(static_image_mode=True, mirrored=mirrored)
                except BaseException:
                    self._made[mirrored] -= 1
                    raise
                self._all.append(detector)
        if detector is None:
            detector = idle.get()
        try:
            yield detector
        finally:
            idle.put(detector)

    def close(self) -> None:
        with self._lock:
            for detector in self._all:
                detector.close()
            self._all.clear()
