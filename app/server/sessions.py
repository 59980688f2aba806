"""Streaming state: what one stream (an HTTP session or a WebSocket connection) remembers between frames.

A stream keeps, per robot, the retargeter's warm start and its own output filter, and owns one tracking hand
detector for its images. The store bounds how many HTTP sessions live at once and ends idle ones.
"""

from __future__ import annotations

import logging
import secrets
import threading
import time
from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from handretarget.record import FrameRecord
from handretarget.retarget.base import RetargetResult
from handretarget.retarget.filters import FilterParams, JointFilter
from handretarget.retarget.mappers import Mapper
from handretarget.server.detectors import Detectors
from handretarget.server.errors import SessionConflict, TooManySessions, UnknownSession
from handretarget.server.recorder import Recorder
from handretarget.server.registry import RobotRegistry
from handretarget.server.schemas import DEFAULT_ROBOT
from handretarget.vision.detector import HandDetector

if TYPE_CHECKING:
    from handretarget.viewer.live import LiveViewer  # only with a viewer: it imports viser

log = logging.getLogger(__name__)


class RobotStream:
    """Warm start and output filter of one stream on one robot."""

    def __init__(self, retargeter: Mapper, filter_params: FilterParams | None, warm_start: bool):
        self.retargeter = retargeter
        self._session = retargeter.new_session(filter=FilterParams())  # unfiltered: this stream filters
        self._filter = JointFilter(filter_params or retargeter.config.filter)
        self._warm_start = warm_start

    def step(self, keypoints, *, frame="world", landmarks="world", image_size=None, t=None) -> RetargetResult:
        """One hand (21, 3) → joints; ``qpos`` filtered by this stream's filter."""
        if not self._warm_start:
            self._session.reset()
        res = self._session.retarget(keypoints, frame=frame, landmarks=landmarks, image_size=image_size)
        q = self._filter(res.qpos_raw, t)
        if not np.isfinite(q).all():  # odd timestamps can blow up one_euro's speed estimate: restart it
            self._filter.reset()
            q = self._filter(res.qpos_raw, t)
        return replace(res, qpos=q)


class StreamState:
    """Use under ``lock``: a stream's frames are solved one at a time, in order."""

    def __init__(
        self,
        robots: RobotRegistry,
        detectors: Detectors,
        *,
        filter: FilterParams | None = None,
        warm_start: bool = True,
        mirrored: bool = False,
        viewer: LiveViewer | None = None,
        label: str = "stream",
    ):
        self.lock = threading.Lock()
        self.filter, self.warm_start, self.mirrored = filter, warm_start, mirrored
        self._robots, self._detectors = robots, detectors
        self._streams: dict[str, RobotStream] = {}
        self._detector: HandDetector | None = None
        self.recorder: Recorder | None = None  # an HTTP session's recording (POST /v1/recordings)
        self.viewer, self.label = viewer, label  # the browser viewer, if the server shows one; the name it shows

    def publish(self, robot: str, frames: Callable[[], list[FrameRecord]]) -> None:
        """Frames just solved on this stream (built only if someone takes them): the newest to the viewer
        (never waits), all to the recording (on disk when this returns, or RecordingStopped). Under ``lock``."""
        if self.recorder is None and self.viewer is None:
            return
        records = frames()
        if self.viewer is not None and records:
            self.viewer.publish(robot, records[-1], self.label)
        if self.recorder is not None:
            self.recorder.write(records)

    def robot(self, name: str) -> RobotStream:
        if name not in self._streams:
            self._streams[name] = RobotStream(self._robots.get(name), self.filter, self.warm_start)
        return self._streams[name]

    def detector(self) -> HandDetector:
        if self._detector is None:
            self._detector = self._detectors.tracking(mirrored=self.mirrored)
        return self._detector

    def close(self) -> None:
        with self.lock:
            if self.recorder is not None:
                self.recorder.stop("its session ended")
            if self._detector is not None:
                self._detector.close()
                self._detector = None


class ServiceSession(StreamState):
    def __init__(self, session_id: str, robot: str, robots: RobotRegistry, detectors: Detectors, **options):
        super().__init__(robots, detectors, label=f"session {session_id[:8]}", **options)
        self.id, self.robot_name = session_id, robot
        self.last_used = 0.0

    def filter_params(self) -> FilterParams:
        return self.filter or self._robots.get(self.robot_name).config.filter


class SessionStore:
    def __init__(
        self,
        robots: RobotRegistry,
        detectors: Detectors,
        *,
        max_sessions: int,
        idle_s: float,
        clock: Callable[[], float] = time.monotonic,
        viewer: LiveViewer | None = None,
    ):
        self.robots, self.detectors, self.viewer = robots, detectors, viewer
        self.max_sessions, self.idle_s = max_sessions, idle_s
        self._clock = clock
        self._sessions: dict[str, ServiceSession] = {}
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._sessions)

    def create(self, robot: str = DEFAULT_ROBOT, **options) -> ServiceSession:
        """``options``: filter, warm_start, mirrored (see ``StreamState``)."""
        self.robots.get(robot)  # an unknown robot fails here, and a known one is built before the first frame
        self.expire()
        with self._lock:
            if len(self._sessions) >= self.max_sessions:
                raise TooManySessions(
                    f"sessions: all {self.max_sessions} are in use; DELETE one or wait {self.idle_s:g} s for "
                    "idle ones to expire"
                )
            session = ServiceSession(
                secrets.token_urlsafe(16), robot, self.robots, self.detectors, viewer=self.viewer, **options
            )
            session.last_used = self._clock()
            self._sessions[session.id] = session
        return session

    def get(self, session_id: str) -> ServiceSession:
        self.expire()
        with self._lock:
            session = self._sessions.get(session_id)
            if session is None:
                raise UnknownSession(f"session: no live session {session_id!r} (deleted, expired, or never made)")
            session.last_used = self._clock()
            return session

    def touch(self, session: ServiceSession) -> None:
        """A frame on a stream bound to ``session``: it is in use, so it does not expire (nor stop its recording)."""
        with self._lock:
            session.last_used = self._clock()

    def resolve(self, session_id: str | None, robot: str | None) -> tuple[ServiceSession | None, str]:
        """The session a request names (or None) and the robot to solve for."""
        if session_id is None:
            return None, self.robots.check(robot or DEFAULT_ROBOT)
        session = self.get(session_id)
        if robot is not None and robot != session.robot_name:
            raise SessionConflict(f"robot: {robot!r}, but session {session_id!r} drives {session.robot_name!r}")
        return session, session.robot_name

    def delete(self, session_id: str) -> None:
        with self._lock:
            session = self._sessions.pop(session_id, None)
        if session is None:
            raise UnknownSession(f"session: no live session {session_id!r} (deleted, expired, or never made)")
        session.close()

    def expire(self) -> int:
        """End the sessions idle longer than ``idle_s``; returns how many."""
        now = self._clock()
        with self._lock:
            old = [s for s in self._sessions.values() if now - s.last_used > self.idle_s]
            for s in old:
                del self._sessions[s.id]
        for s in old:
            log.info("session %s expired after %.0f s idle", s.id, now - s.last_used)
            s.close()
        return len(old)

    def close_all(self) -> None:
        with self._lock:
            sessions = list(self._sessions.values())
            self._sessions.clear()
        for s in sessions:
            s.close()
