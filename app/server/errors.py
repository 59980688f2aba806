"""The one mapping from exceptions to HTTP statuses and WebSocket error messages.

Every error leaves the service as ``{"error": {"code", "message"}}``: the same body over HTTP and inside a
WebSocket ``{"type": "error", ...}`` message, so a client handles one format.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from http import HTTPStatus

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import ValidationError
from starlette.exceptions import HTTPException as StarletteHTTPException

from handretarget.errors import (
    ConfigError,
    InvalidImage,
    InvalidInput,
    RetargetError,
    StorageError,
    UnknownCalibration,
    UnknownRecording,
    UnknownRobot,
    UrdfMissing,
)

log = logging.getLogger(__name__)


class ServiceError(RetargetError):
    """A problem of the service itself (auth, limits, sessions); ``status`` and ``code`` say which."""

    status = 400
    code = "bad_request"


class Unauthorized(ServiceError):
    status, code = 401, "unauthorized"


class UnknownSession(ServiceError, LookupError):
    status, code = 404, "unknown_session"


class SessionConflict(ServiceError):
    status, code = 409, "session_conflict"


class PayloadTooLarge(ServiceError):
    status, code = 413, "payload_too_large"


class UnsupportedMediaType(ServiceError):
    status, code = 415, "unsupported_media_type"


class RecordingConflict(ServiceError):
    """A session that already records, or a change to a recording that has stopped."""

    status, code = 409, "recording_conflict"


class RecordingStopped(ServiceError):
    """A frame solved but not written: its recording stopped (the message says why); the stream goes on."""

    status, code = 507, "recording_stopped"


class TooManySessions(ServiceError):
    status, code = 429, "too_many_sessions"


class DetectorUnavailable(ServiceError):
    status, code = 503, "detector_unavailable"


class BadMessage(ServiceError):
    """A WebSocket message that is not valid JSON, has an unknown ``type`` or mistyped fields."""

    status, code = 400, "bad_message"


@dataclass(frozen=True)
class ErrorInfo:
    status: int
    code: str
    message: str

    def body(self) -> dict:
        return {"error": {"code": self.code, "message": self.message}}


# Most specific first: UnknownRobot is a ConfigError, InvalidImage an InvalidInput.
_LIBRARY_ERRORS: tuple[tuple[type[RetargetError], int, str], ...] = (
    (UnknownRobot, 404, "unknown_robot"),
    (UrdfMissing, 503, "robot_unavailable"),
    (UnknownCalibration, 404, "unknown_calibration"),
    (UnknownRecording, 404, "unknown_recording"),
    (StorageError, 507, "storage_unavailable"),
    (InvalidImage, 422, "invalid_image"),
    (InvalidInput, 422, "invalid_input"),
    (ConfigError, 422, "config_error"),
    (RetargetError, 400, "retarget_error"),
)


def describe(exc: BaseException) -> ErrorInfo:
    """Status, code and message for any exception; anything unforeseen is a 500 and is logged."""
    if isinstance(exc, ServiceError):
        return ErrorInfo(exc.status, exc.code, str(exc))
    for cls, status, code in _LIBRARY_ERRORS:
        if isinstance(exc, cls):
            return ErrorInfo(status, code, str(exc))
    if isinstance(exc, (RequestValidationError, ValidationError)):
        return ErrorInfo(422, "validation_error", summarise(exc.errors()))
    if isinstance(exc, StarletteHTTPException):
        return ErrorInfo(exc.status_code, _status_code_name(exc.status_code), str(exc.detail))
    log.error("unhandled error", exc_info=exc)
    return ErrorInfo(500, "internal_error", "internal server error")


def _status_code_name(status: int) -> str:
    try:
        phrase = HTTPStatus(status).phrase
    except ValueError:
        return "error"
    return phrase.lower().replace(" ", "_").replace("-", "_")


def _is_union_tag(part) -> bool:
    return isinstance(part, str) and "[" in part  # e.g. 'list[list[float]]', a member of a union


def _closest_union_member(errors: list[dict]) -> list[dict]:
    """A value that fits no member of a union fails each; report only the member it came closest to (the
    one with the fewest errors), so '(21, 3) or (T, 21, 3)' complaints read as one."""
    by_field: dict[tuple, dict[str, list[dict]]] = {}
    plain = []
    for e in errors:
        loc = tuple(e.get("loc", ()))
        i = next((i for i, part in enumerate(loc) if _is_union_tag(part)), None)
        if i is None:
            plain.append(e)
        else:
            by_field.setdefault(loc[:i], {}).setdefault(loc[i], []).append(e)
    return plain + [e for members in by_field.values() for e in min(members.values(), key=len)]


def summarise(errors, limit: int = 3) -> str:
    """Pydantic errors → 'field.path: problem; ...' without echoing the input (it may be huge or NaN)."""
    errors = _closest_union_member(list(errors))
    parts = []
    for e in errors[:limit]:
        loc = [str(x) for x in e.get("loc", ()) if not (_is_union_tag(x) or x == "body")]
        parts.append(f"{'.'.join(loc) or 'body'}: {e.get('msg', 'invalid')}")
    more = f" (and {len(errors) - limit} more)" if len(errors) > limit else ""
    return "; ".join(parts) + more


# Pydantic's error types for a well-typed value outside what is taken: a bound, a length, a choice.
_OUT_OF_RANGE = frozenset({
    "greater_than", "greater_than_equal", "less_than", "less_than_equal", "too_short", "too_long",
    "string_too_short", "string_too_long", "literal_error",
})  # fmt: skip


def message_error(kind: str, errors, hint: str = "") -> BadMessage | InvalidInput:
    """A WebSocket message that failed validation. Mistyped JSON (a string for a number, a key missing or
    extra, NaN) is a ``bad_message``; well-typed values out of range or not among the choices are
    ``invalid_input``, as a route's own checks of meaning are."""
    errors = _closest_union_member(list(errors))
    cls = InvalidInput if all(e.get("type") in _OUT_OF_RANGE for e in errors) else BadMessage
    return cls(f"{kind} message: {summarise(errors)}{hint}")


def error_response(exc: BaseException) -> JSONResponse:
    info = describe(exc)
    headers = {"WWW-Authenticate": "Bearer"} if info.status == 401 else None
    return JSONResponse(info.body(), status_code=info.status, headers=headers)


async def _handle(request: Request, exc: Exception) -> JSONResponse:
    return error_response(exc)


def install(app: FastAPI) -> None:
    """Route every error through ``describe``, FastAPI's own validation errors and 404/405s included."""
    for cls in (RetargetError, RequestValidationError, StarletteHTTPException, Exception):
        app.add_exception_handler(cls, _handle)

