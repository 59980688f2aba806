"""What routes receive, as ``Annotated`` aliases over ``app.state``; tests swap the objects behind them."""

from __future__ import annotations

import secrets
from typing import Annotated

from fastapi import Depends
from starlette.requests import HTTPConnection

from app.human.exoskeleton.store import CalibrationStore
from app.server.detectors import Detectors
from app.server.errors import Unauthorized
from app.server.registry import RobotRegistry
from app.server.sessions import SessionStore
from app.server.settings import Settings


def get_settings(conn: HTTPConnection) -> Settings:
    return conn.app.state.settings


def get_robots(conn: HTTPConnection) -> RobotRegistry:
    return conn.app.state.robots


def get_sessions(conn: HTTPConnection) -> SessionStore:
    return conn.app.state.sessions


def get_detectors(conn: HTTPConnection) -> Detectors:
    return conn.app.state.detectors


def get_calibrations(conn: HTTPConnection) -> CalibrationStore:
    return conn.app.state.calibrations


SettingsDep = Annotated[Settings, Depends(get_settings)]
CalibrationsDep = Annotated[CalibrationStore, Depends(get_calibrations)]
RobotsDep = Annotated[RobotRegistry, Depends(get_robots)]
SessionsDep = Annotated[SessionStore, Depends(get_sessions)]
DetectorsDep = Annotated[Detectors, Depends(get_detectors)]


def check_token(settings: Settings, conn: HTTPConnection, allow_query: bool = False) -> None:
    """Unauthorized unless no token is configured or the request carries it (``Authorization: Bearer``;
    for a WebSocket also ``?token=``, since browsers cannot set headers on one)."""
    expected = settings.token_value()
    if expected is None:
        return
    scheme, _, given = conn.headers.get("authorization", "").partition(" ")
    if scheme.lower() != "bearer" or not given:
        given = conn.query_params.get("token", "") if allow_query else ""
    if not secrets.compare_digest(given.strip().encode(), expected.encode()):
        raise Unauthorized("authorization: send 'Authorization: Bearer <token>' (the server's HANDRETARGET_TOKEN)")


def require_token(conn: HTTPConnection, settings: SettingsDep) -> None:
    check_token(settings, conn)


Authorized = Depends(require_token)
