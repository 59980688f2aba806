"""What routes receive, as ``Annotated`` aliases over ``app.state``; tests swap the objects behind them."""

from __future__ import annotations

import secrets
from typing import Annotated, Any

from fastapi import Depends
from starlette.requests import HTTPConnection

from handretarget.human.exoskeleton.store import CalibrationStore
from handretarget.server.detectors import Detectors
from handretarget.server.errors import Unauthorized
from handretarget.server.logs import SUBPROTOCOL
from handretarget.server.recordings import Recordings
from handretarget.server.registry import RobotRegistry
from handretarget.server.sessions import SessionStore
from handretarget.server.settings import Settings


def get_settings(conn: HTTPConnection) -> Settings:
    return conn.app.state.settings


def get_robots(conn: HTTPConnection) -> RobotRegistry:
    return conn.app.state.robots


def get_sessions(conn: HTTPConnection) -> SessionStore:
    return conn.app.state.sessions


def get_detectors(conn: HTTPConnection) -> Detectors:
    return conn.app.state.detectors


def get_viewer(conn: HTTPConnection):
    """The server's ``handretarget.viewer.live.LiveViewer``, or None without ``viewer_port``."""
    return conn.app.state.viewer


def get_calibrations(conn: HTTPConnection) -> CalibrationStore:
    return conn.app.state.calibrations


def get_recordings(conn: HTTPConnection) -> Recordings:
    return conn.app.state.recordings


SettingsDep = Annotated[Settings, Depends(get_settings)]
CalibrationsDep = Annotated[CalibrationStore, Depends(get_calibrations)]
RecordingsDep = Annotated[Recordings, Depends(get_recordings)]
RobotsDep = Annotated[RobotRegistry, Depends(get_robots)]
SessionsDep = Annotated[SessionStore, Depends(get_sessions)]
DetectorsDep = Annotated[Detectors, Depends(get_detectors)]
ViewerDep = Annotated[Any, Depends(get_viewer)]  # Any: the viewer's module imports viser, loaded only when used


def check_token(settings: Settings, conn: HTTPConnection, allow_query: bool = False) -> None:
    """Unauthorized unless no token is configured or the request carries it: ``Authorization: Bearer``, or for
    a WebSocket (``allow_query``) also the subprotocols ``[SUBPROTOCOL, token]`` or ``?token=``, since
    browsers cannot set headers on one; the subprotocol keeps the token out of URLs and access logs."""
    expected = settings.token_value()
    if expected is None:
        return
    scheme, _, given = conn.headers.get("authorization", "").partition(" ")
    if scheme.lower() != "bearer" or not given:
        given = (_offered_token(conn) or conn.query_params.get("token", "")) if allow_query else ""
    if not secrets.compare_digest(given.strip().encode(), expected.encode()):
        raise Unauthorized(
            "authorization: send 'Authorization: Bearer <token>' (the server's HANDRETARGET_TOKEN); a WebSocket "
            f"may offer the subprotocols '{SUBPROTOCOL}', '<token>' instead"
        )


def _offered(conn: HTTPConnection) -> list[str]:
    return [p.strip() for p in conn.headers.get("sec-websocket-protocol", "").split(",") if p.strip()]


def _offered_token(conn: HTTPConnection) -> str:
    """The subprotocol after ``SUBPROTOCOL`` in the client's offer, or ""."""
    offered = _offered(conn)
    if SUBPROTOCOL in offered[:-1]:
        return offered[offered.index(SUBPROTOCOL) + 1]
    return ""


def accepted_subprotocol(conn: HTTPConnection) -> str | None:
    """What a WebSocket's accept echoes: ``SUBPROTOCOL`` when offered (a browser fails a handshake that offers
    subprotocols and gets none back), never the token."""
    return SUBPROTOCOL if SUBPROTOCOL in _offered(conn) else None


# What answers without the token: a load balancer or a script probes /health, and holds no secret to send.
PUBLIC_PATHS = frozenset({"/health"})


def require_token(conn: HTTPConnection, settings: SettingsDep) -> None:
    """The app's dependency, so that every FastAPI route, HTTP or WebSocket, however it is added, is closed
    unless its path is in ``PUBLIC_PATHS``. Raised here, before a WebSocket's handshake, the refusal is an HTTP
    401 with the usual error body (the exception handler's response becomes the WebSocket's denial response)."""
    path = conn.scope["path"].removeprefix(conn.scope.get("root_path", ""))  # as the route was matched
    if path not in PUBLIC_PATHS:
        check_token(settings, conn, allow_query=conn.scope["type"] == "websocket")


Authorized = Depends(require_token)
