"""The server's recordings: those on disk (``<data_dir>/recordings``) and the live ones, each bound to one
HTTP session.

A recording records a session, not a connection: the session is the one stream a REST call can name, it
fixes the robot (so the recording has one joint order and one config hash), and every transport that solves
on it (``/v1/stream?session=``, ``/v1/frames?session=``, ``/v1/retarget`` with ``session``) is recorded the
same way. A session records into one recording at a time; deleting the session, or its expiry, stops it.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from handretarget.errors import StorageError, UnknownRecording
from handretarget.record import RecordingInfo, RecordingMeta, RecordingStore, check_id
from handretarget.server.errors import RecordingConflict
from handretarget.server.recorder import Recorder
from handretarget.server.registry import RobotRegistry
from handretarget.server.sessions import SessionStore


@dataclass(frozen=True)
class RecordingView:
    """A recording as stored, and what the server knows of it beyond the file: live or not, and why not."""

    info: RecordingInfo
    recorder: Recorder | None  # this server's, when it made the recording

    @property
    def live(self) -> bool:
        return self.recorder is not None and self.recorder.active


class Recordings:
    def __init__(self, store: RecordingStore, sessions: SessionStore, robots: RobotRegistry):
        self.store, self._sessions, self._robots = store, sessions, robots
        self._recorders: dict[str, Recorder] = {}  # made by this server; stopped ones keep their reason
        self._lock = threading.Lock()

    def start(self, session_id: str, *, operator: str = "", calibration: str | None = None,
              task: str | None = None) -> RecordingView:  # fmt: skip
        """Record the session's frames from now on; with ``task``, in a first episode opened at once."""
        session = self._sessions.get(session_id)
        mapper = self._robots.get(session.robot_name)
        meta = RecordingMeta.of(mapper.config, robot=session.robot_name, operator=operator, calibration=calibration,
                                source=f"session {session_id}")  # fmt: skip
        with self._lock:
            running = session.stream.recorder  # the server attaches only its Recorders
            if isinstance(running, Recorder) and running.active:
                raise RecordingConflict(
                    f"session: {session_id!r} already records into {running.id}; stop that one first"
                )
            writer = self.store.create(meta)
            recorder = Recorder(writer, session_id)
            if task is not None:
                try:
                    recorder.begin_episode(task)
                except StorageError:
                    writer.abandon()
                    self.store.delete(writer.id)
                    raise
            session.stream.recorder = self._recorders[writer.id] = recorder
        return self.view(writer.id)

    def recorder(self, recording_id: str) -> Recorder | None:
        """This server's recorder of the recording (live or stopped), None for one it did not make."""
        return self._recorders.get(recording_id)

    def _live(self, recording_id: str) -> Recorder:
        recorder = self._recorders.get(check_id(recording_id))
        if recorder is None or not recorder.active:
            self.store.path(recording_id)  # UnknownRecording when there is no such recording at all
            why = "" if recorder is None or recorder.stopped_reason is None else f" ({recorder.stopped_reason})"
            raise RecordingConflict(f"recording {recording_id} is stopped{why}; start a new recording")
        return recorder

    def begin_episode(self, recording_id: str, task: str) -> int:
        """A new episode (the open one, if any, is closed as stopped); its index."""
        return self._live(recording_id).begin_episode(task)

    def end_episode(self, recording_id: str, index: int) -> None:
        """Stop episode ``index`` if it is the open one; a closed one stays as it is."""
        recorder = self._recorders.get(check_id(recording_id))
        if recorder is not None and recorder.active and recorder.writer.episode == index:
            recorder.end_episode()
        elif not any(e.index == index for e in self.store.info(recording_id).episodes):
            raise UnknownRecording(f"recording {recording_id}: no episode {index}")

    def stop(self, recording_id: str) -> None:
        """Stop recording (the open episode closes as stopped); stopping a stopped one changes nothing."""
        recorder = self._recorders.get(check_id(recording_id))
        if recorder is not None:
            recorder.stop("stopped by request")
        self.store.path(recording_id)

    def delete(self, recording_id: str) -> None:
        self.stop(recording_id)
        self.store.delete(recording_id)
        with self._lock:
            self._recorders.pop(recording_id, None)

    def view(self, recording_id: str) -> RecordingView:
        return RecordingView(self.store.info(recording_id), self._recorders.get(recording_id))

    def list(self) -> list[RecordingView]:
        return [RecordingView(info, self._recorders.get(info.id)) for info in self.store.list()]
