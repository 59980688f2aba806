"""``/v1/stream``: the WebSocket. Keypoint messages, any input device's readings (``hand`` messages) or
binary images in, one result per solved message out.

Each connection has its own streaming state (warm start, filter, tracking detector), or uses an HTTP
session's with ``?session=``, and then, while the session records (``POST /v1/recordings``), each solved
frame is written to the recording before its result is sent. The messages are ``handretarget.server.messages``; the
plumbing (latest-wins, threads, stamping) is ``handretarget.server.transport``.
"""

from __future__ import annotations

import logging

import anyio
import numpy as np
from fastapi import APIRouter, WebSocket
from pydantic import BaseModel
from starlette.concurrency import run_in_threadpool

from handretarget.errors import InvalidInput, RetargetError
from handretarget.human.devices import device_class
from handretarget.server import pipeline, wire
from handretarget.server.deps import (
    DetectorsDep,
    RobotsDep,
    SessionsDep,
    SettingsDep,
    ViewerDep,
    accepted_subprotocol,
)
from handretarget.server.errors import BadMessage, SessionConflict, error_response
from handretarget.server.messages import (
    FrameResultMessage,
    HandMessage,
    ImageMessage,
    KeypointsMessage,
    ResultMessage,
    serve,
)
from handretarget.server.queries import StreamQuery, parse_query
from handretarget.server.sessions import server_stream
from handretarget.server.transport import Message

log = logging.getLogger(__name__)
router = APIRouter()


@router.websocket("/v1/stream")
async def stream(
    websocket: WebSocket,
    settings: SettingsDep,
    robots: RobotsDep,
    sessions: SessionsDep,
    detectors: DetectorsDep,
    viewer: ViewerDep,
) -> None:
    """Query: ``StreamQuery``'s parameters, and ``token``."""
    try:
        q = parse_query(StreamQuery, websocket.query_params)
        bound, robot = await run_in_threadpool(sessions.resolve, q.session, q.robot)
    except RetargetError as exc:  # refused before the handshake: an HTTP answer with the usual error body
        await websocket.send_denial_response(error_response(exc))
        return
    await websocket.accept(subprotocol=accepted_subprotocol(websocket))
    state = bound.stream if bound is not None else server_stream(
        robots, detectors, devices=sessions.devices,
        mirrored=q.mirrored, viewer=viewer, label=f"websocket {id(websocket) % 10**6:06d}"
    )

    def robot_of(message: KeypointsMessage | HandMessage | ImageMessage) -> str:
        name = message.robot or robot
        if bound is not None and name != bound.robot_name:
            raise SessionConflict(f"robot: {name!r}, but session {bound.id!r} drives {bound.robot_name!r}")
        return robots.check(name)

    def prepare(message: Message) -> tuple[str, BaseModel | None]:
        """On the event loop: cheap checks, so a bad message never overwrites a good one waiting; a device's
        reading is checked against its fields here."""
        if not isinstance(message, (KeypointsMessage, HandMessage, ImageMessage)):
            raise _not_here(message)
        name = robot_of(message)
        if isinstance(message, KeypointsMessage) and np.ndim(message.keypoints) != 2:
            raise InvalidInput(f"keypoints: one hand (21, 3) per message, got {np.shape(message.keypoints)}")
        if isinstance(message, HandMessage):
            return name, device_class(message.device).check(message.reading)
        return name, None

    def solve(message: Message, prepared: tuple[str, BaseModel | None]) -> Message:
        name, fields = prepared
        names = robots.get(name).joint_names
        if bound is not None:
            sessions.touch(bound)  # streaming on a session keeps it (and its recording) alive
        if isinstance(message, HandMessage):
            read = state.read(name, message.device, fields, t=message.t, seq=message.seq)
            return wire.command(ResultMessage, name, names, read)
        if isinstance(message, ImageMessage):
            seen = pipeline.process_frame(
                message.data,
                robots=robots,
                detectors=detectors,
                stream=state,
                robot=name,
                max_pixels=settings.max_image_pixels,
                decode_min_side=settings.decode_min_side,
                t=message.t,
                seq=message.seq,
            )
            return wire.frame(FrameResultMessage, name, names, seen)
        if not isinstance(message, KeypointsMessage):  # prepare refused it already
            raise _not_here(message)
        res = pipeline.retarget_keypoints(  # one hand: prepare refused T hands
            robots,
            state,
            name,
            message.keypoints,
            frame=message.frame or "world",
            landmarks=message.landmarks or "world",
            image_size=message.image_size,
            t=message.t,
            seq=message.seq,
        )
        return wire.command(ResultMessage, name, names, res)

    try:
        await serve(websocket, prepare=prepare, solve=solve, max_bytes=settings.max_body_bytes)
    finally:
        if bound is None:
            with anyio.CancelScope(shield=True):  # a cancelled handler must still release its detector
                await run_in_threadpool(state.close)


def _not_here(message: Message) -> BadMessage:
    where = {"teleop": "/v1/teleop", "exo": "/v1/exoskeleton"}.get(message.type, "another route")
    return BadMessage(f"type: {message.type!r} messages go to {where}; /v1/stream takes keypoints, hand or images")
