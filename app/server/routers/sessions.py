"""``POST /v1/sessions``, ``DELETE /v1/sessions/{session_id}``: stateful streams over plain HTTP."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path

from handretarget.server.deps import SessionsDep
from handretarget.server.schemas import SessionCreate, SessionDeleted, SessionResponse, error_responses

router = APIRouter(prefix="/v1", tags=["sessions"])


# OpenAPI links: a client (or schemathesis' stateful phase) can follow a created session to its uses.
_SESSION_ID = "$response.body#/session"
LINKS = {
    "DeleteSession": {"operationId": "delete_session", "parameters": {"session_id": _SESSION_ID}},
    "PostFrameOnSession": {"operationId": "post_frame", "parameters": {"session": _SESSION_ID}},
}


@router.post(
    "/sessions",
    status_code=201,
    response_model=SessionResponse,
    responses={201: {"description": "The new session", "links": LINKS}, **error_responses(401, 404, 422, 429)},
)
def create_session(body: SessionCreate, sessions: SessionsDep) -> SessionResponse:
    s = sessions.create(body.robot, filter=body.filter, warm_start=body.warm_start, mirrored=body.mirrored)
    return SessionResponse(
        session=s.id,
        robot=s.robot_name,
        filter=s.filter_params(),
        warm_start=s.stream.warm_start,
        mirrored=s.mirrored,
        idle_timeout_s=sessions.idle_s,
    )


@router.delete("/sessions/{session_id}", response_model=SessionDeleted, responses=error_responses(401, 404, 422))
def delete_session(session_id: Annotated[str, Path(max_length=64)], sessions: SessionsDep) -> SessionDeleted:
    sessions.delete(session_id)
    return SessionDeleted(session=session_id)
