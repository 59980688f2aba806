"""``POST /v1/frames``: one image → the hand in it and the robot's joints.

The image is the raw body (``image/jpeg``, ``image/png``) or the multipart field ``file``. With
``?session=`` the session's tracking detector, warm start and filter are used, frames in order.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Request
from starlette.concurrency import run_in_threadpool
from starlette.datastructures import UploadFile

from handretarget.errors import InvalidImage
from handretarget.server import pipeline, wire
from handretarget.server.deps import DetectorsDep, RobotsDep, SessionsDep, SettingsDep
from handretarget.server.errors import UnsupportedMediaType
from handretarget.server.schemas import error_responses
from handretarget.server.wire import FrameOut

router = APIRouter(prefix="/v1", tags=["frames"])

IMAGE_TYPES = ("image/jpeg", "image/png")
_BINARY = {"schema": {"type": "string", "format": "binary"}}
FRAME_BODY = {
    "requestBody": {
        "required": True,
        "description": "One JPEG or PNG image: the raw body, or the multipart field `file`.",
        "content": {
            "image/jpeg": _BINARY,
            "image/png": _BINARY,
            "multipart/form-data": {
                "schema": {
                    "type": "object",
                    "properties": {"file": {"type": "string", "format": "binary"}},
                    "required": ["file"],
                }
            },
        },
    }
}


async def read_image_body(request: Request, max_bytes: int) -> bytes:
    content_type = request.headers.get("content-type", "")
    kind = content_type.split(";", 1)[0].strip().lower()
    if kind in IMAGE_TYPES:
        return await request.body()
    if kind == "multipart/form-data":
        async with request.form(max_files=1, max_fields=16, max_part_size=max_bytes) as form:
            part = form.get("file")
            if not isinstance(part, UploadFile):
                raise InvalidImage("file: the multipart body has no file field 'file'")
            return await part.read()
    raise UnsupportedMediaType(
        f"content-type: {content_type or 'none'!r}; send image/jpeg, image/png, or multipart/form-data "
        "with the image in the field 'file'"
    )


@router.post(
    "/frames",
    response_model=FrameOut,
    responses=error_responses(400, 401, 404, 409, 413, 415, 422, 503),
    openapi_extra=FRAME_BODY,
)
async def post_frame(
    request: Request,
    robots: RobotsDep,
    sessions: SessionsDep,
    detectors: DetectorsDep,
    settings: SettingsDep,
    robot: Annotated[str | None, Query(min_length=1, max_length=128, description="Default: allegro_right.")] = None,
    session: Annotated[str | None, Query(min_length=1, max_length=64, description="From POST /v1/sessions.")] = None,
    seq: Annotated[int | None, Query(ge=-(2**63), le=2**63 - 1, description="Echoed.")] = None,
    t: Annotated[float | None, Query(allow_inf_nan=False, description="Client timestamp (s).")] = None,
    mirrored: Annotated[bool, Query(description="Without a session: the image is a selfie view.")] = False,
) -> FrameOut:
    data = await read_image_body(request, settings.max_body_bytes)
    bound, robot_name = await run_in_threadpool(sessions.resolve, session, robot)
    seen = await run_in_threadpool(
        pipeline.process_frame,
        data,
        robots=robots,
        detectors=detectors,
        stream=None if bound is None else bound.stream,
        robot=robot_name,
        max_pixels=settings.max_image_pixels,
        decode_min_side=settings.decode_min_side,
        mirrored=mirrored,
        t=t,
        seq=seq,
    )
    return wire.frame(FrameOut, robot_name, robots.get(robot_name).joint_names, seen, seq=seq, session=session)
