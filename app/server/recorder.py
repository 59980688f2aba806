"""A recording bound to one HTTP session: every frame solved on the session while an episode is open is
written, and committed, before its answer leaves the server.

A write that fails (a full disk, a file that became unwritable) stops the recording: that frame's answer is
a ``recording_stopped`` error saying why, and the session's later frames are answered as usual, unrecorded.
So an answered frame is a recorded one for as long as the recording runs, and none is lost silently.
"""

from __future__ import annotations

import logging
import threading

from handretarget.errors import StorageError
from handretarget.record import FrameRecord, RecordingWriter
from handretarget.server.errors import RecordingStopped

log = logging.getLogger(__name__)


class Recorder:
    def __init__(self, writer: RecordingWriter, session_id: str):
        self.writer, self.id, self.session_id = writer, writer.id, session_id
        self.stopped_reason: str | None = None
        self._lock = threading.Lock()  # a write, an episode change and a stop never interleave

    @property
    def active(self) -> bool:
        return not self.writer.closed

    def publish(self, robot: str, frames: list[FrameRecord]) -> None:
        """As a stream's output (``handretarget.stream.Recording``): ``write``."""
        self.write(frames)

    def write(self, frames: list[FrameRecord]) -> None:
        """On disk when this returns; nothing while no episode is open; RecordingStopped when it cannot be."""
        with self._lock:
            if self.writer.closed or self.writer.episode is None:
                return
            try:
                self.writer.append(frames)
            except StorageError as exc:
                self.writer.abandon()  # the next open closes its episode at the last frame written
                self.stopped_reason = str(exc)
                log.error("recording %s stopped: %s", self.id, exc)
                raise RecordingStopped(
                    f"recording {self.id} stopped and this frame is not in it: {exc}; the stream goes on without "
                    "recording (start a new recording once the disk has room)"
                ) from None

    def begin_episode(self, task: str) -> int:
        with self._lock:
            return self.writer.begin_episode(task)

    def end_episode(self) -> int | None:
        with self._lock:
            return self.writer.end_episode()

    def stop(self, reason: str) -> None:
        """Close the open episode and the recording as stopped; a close that cannot be written is left to
        recovery."""
        with self._lock:
            if self.writer.closed:
                return
            try:
                self.writer.close()
            except StorageError as exc:
                log.error("recording %s: %s; its open episode will be closed as recovered", self.id, exc)
            self.stopped_reason = reason
