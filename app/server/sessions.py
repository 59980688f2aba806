"""HTTP sessions: a stream (``handretarget.stream.Stream``) that outlives one request, named by an id.

The store bounds how many sessions live at once and ends idle ones; each session's stream keeps, per robot,
the warm start and output filter, and owns one tracking hand detector for its images.
"""

from __future__ import annotations

import logging
import secrets
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from handretarget.human.devices import DeviceOptions
from handretarget.retarget.filters import FilterParams
from handretarget.server.detectors import Detectors
from handretarget.server.errors import SessionConflict, TooManySessions, UnknownSession
from handretarget.server.registry import RobotRegistry
from handretarget.server.schemas import DEFAULT_ROBOT
from handretarget.stream import Shown, Stream

if TYPE_CHECKING:
    from handretarget.viewer.live import LiveViewer  # only with a viewer: it imports viser

log = logging.getLogger(__name__)


def server_stream(robots: RobotRegistry, detectors: Detectors, *, mirrored: bool = False,
                  viewer: LiveViewer | None = None, label: str, **options) -> Stream:  # fmt: skip
    """A stream of this server: its robots, a tracking detector of its own, the viewer if the server shows one.
    ``options``: filter, warm_start, devices (``Stream``)."""
    return Stream(robots.get, detector=lambda: detectors.tracking(mirrored=mirrored), label=label,
                  outputs=[] if viewer is None else [Shown(viewer, label)], clock=time.monotonic,
                  **options)  # fmt: skip


@dataclass(eq=False)
class ServiceSession:
    id: str
    robot_name: str
    stream: Stream
    mirrored: bool
    last_used: float = 0.0

    def filter_params(self) -> FilterParams:
        return self.stream.filter or self.stream.mapper(self.robot_name).config.filter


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
        devices: DeviceOptions | None = None,
    ):
        self.robots, self.detectors, self.viewer = robots, detectors, viewer
        self.devices = devices or DeviceOptions()  # what every stream of this server reads its devices with
        self.max_sessions, self.idle_s = max_sessions, idle_s
        self._clock = clock
        self._sessions: dict[str, ServiceSession] = {}
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._sessions)

    def create(self, robot: str = DEFAULT_ROBOT, **options) -> ServiceSession:
        """``options``: filter, warm_start, mirrored (see ``server_stream``)."""
        self.robots.get(robot)  # an unknown robot fails here, and a known one is built before the first frame
        self.expire()
        with self._lock:
            if len(self._sessions) >= self.max_sessions:
                raise TooManySessions(
                    f"sessions: all {self.max_sessions} are in use; DELETE one or wait {self.idle_s:g} s for "
                    "idle ones to expire"
                )
            session_id = secrets.token_urlsafe(16)
            stream = server_stream(self.robots, self.detectors, viewer=self.viewer, label=f"session {session_id[:8]}",
                                   devices=self.devices, **options)  # fmt: skip
            session = ServiceSession(session_id, robot, stream, options.get("mirrored", False), self._clock())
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
        session.stream.close("its session ended")

    def expire(self) -> int:
        """End the sessions idle longer than ``idle_s``; returns how many."""
        now = self._clock()
        with self._lock:
            old = [s for s in self._sessions.values() if now - s.last_used > self.idle_s]
            for s in old:
                del self._sessions[s.id]
        for s in old:
            log.info("session %s expired after %.0f s idle", s.id, now - s.last_used)
            s.stream.close("its session ended")
        return len(old)

    def close_all(self) -> None:
        with self._lock:
            sessions = list(self._sessions.values())
            self._sessions.clear()
        for s in sessions:
            s.stream.close("its session ended")
