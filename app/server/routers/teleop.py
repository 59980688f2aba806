"""``/v1/teleop``: a teleoperation session on the WebSocket — the hand (keypoints, glove values, or any input
device's reading) in, the command, the predictive display, the delayed remote hand and the operator's delayed
feedback out.

Query: ``TeleopQuery``'s parameters (``robot``: a config with a ``grasp:`` section, default the session's
robot, else ``three_finger``; ``session``: an HTTP session whose recording, while one runs, gets each frame —
the hand as given (keypoints, or the glove's joint angles), the command and the solve — before its answer
goes out; ``display``; ``delay_s``; ``seed``), and ``token``. With the server's ``udp_port`` set, the commands
the remote hand executes also go out over UDP. Each command is shown in the viewer, when the server has one.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import anyio
from fastapi import APIRouter, WebSocket
from pydantic import BaseModel
from starlette.concurrency import run_in_threadpool

from handretarget.errors import InvalidInput, RetargetError
from handretarget.human.devices import device_class
from handretarget.server.deps import (
    DetectorsDep,
    RobotsDep,
    SessionsDep,
    SettingsDep,
    ViewerDep,
    accepted_subprotocol,
)
from handretarget.server.errors import BadMessage, error_response
from handretarget.server.messages import TeleopCommandMessage, TeleopStateMessage, serve
from handretarget.server.queries import TeleopQuery, parse_query
from handretarget.server.sessions import server_stream
from handretarget.server.transport import Message
from handretarget.sim.capabilities import HasGrasp
from handretarget.stream import Into, Stream
from handretarget.teleop.delay import DelayParams
from handretarget.teleop.link import TeleopLink, state_json
from handretarget.teleop.udp import UdpSender

log = logging.getLogger(__name__)
router = APIRouter()
DEFAULT_TELEOP_ROBOT = "three_finger"
_Prepared = tuple[str, BaseModel]  # the input device's kind and its reading, checked


def _link(settings, robots, query: TeleopQuery, name: str) -> TeleopLink:
    """Build the link (PyBullet scenes: in a worker thread); InvalidInput for a robot the scenes cannot
    hold. What was built is closed again if a later part fails."""
    mapper = robots.get(name)
    if not isinstance(mapper.config, HasGrasp):  # the scenes' contact forces and stability thresholds
        raise InvalidInput(
            f"robot: {name!r} is not a config with a grasp: section (a three-finger teleop config such as "
            "three_finger); the teleop scene needs one"
        )
    delay = DelayParams(constant_s=query.delay_s, seed=query.seed)  # InvalidInput naming a bad value
    udp = None
    if settings.udp_port is not None:
        udp = UdpSender(
            mapper.joint_names, settings.udp_host, settings.udp_port, settings.udp_rate_hz, settings.udp_format
        )
    try:
        return TeleopLink(mapper, delay, display=query.display, udp=udp)
    except BaseException:
        if udp is not None:
            udp.close()
        raise


@router.websocket("/v1/teleop")
async def teleop(
    websocket: WebSocket,
    settings: SettingsDep,
    robots: RobotsDep,
    sessions: SessionsDep,
    detectors: DetectorsDep,
    viewer: ViewerDep,
) -> None:
    try:
        query = parse_query(TeleopQuery, websocket.query_params)
        bound, name = None, robots.check(query.robot or DEFAULT_TELEOP_ROBOT)
        if query.session is not None:
            bound, name = await run_in_threadpool(sessions.resolve, query.session, query.robot)
        link = await run_in_threadpool(_link, settings, robots, query, name)
    except RetargetError as exc:
        await websocket.send_denial_response(error_response(exc))
        return
    # A stream of its own (the config's filter and warm start, as the link expects), publishing to the bound
    # session's stream (its recording, its viewer label) or, unbound, to the viewer.
    label = f"teleop {id(websocket) % 10**6:06d}"
    if bound is not None:
        stream = Stream(robots.get, outputs=[Into(bound.stream)], devices=sessions.devices, label=label,
                        clock=time.monotonic)
    else:
        stream = server_stream(robots, detectors, devices=sessions.devices, viewer=viewer, label=label)
    try:
        await websocket.accept(subprotocol=accepted_subprotocol(websocket))
    except BaseException:
        with anyio.CancelScope(shield=True):
            await run_in_threadpool(link.close)
            await run_in_threadpool(stream.close)
        raise

    def prepare(message: Message) -> _Prepared:
        """On the event loop: the one input the message gives (keypoints, glove values, or any device's
        reading), checked against that device's fields."""
        if not isinstance(message, TeleopCommandMessage):
            raise _not_here(message)
        given = [message.keypoints is not None, message.glove is not None, message.device is not None]
        if sum(given) != 1 or (message.device is None) != (message.reading is None):
            raise InvalidInput("teleop message: give exactly one of keypoints (21, 3), glove (18 raw values), or "
                               "device with its reading")  # fmt: skip
        reading: dict[str, Any]
        if message.keypoints is not None:
            kind, reading = "keypoints", {"keypoints": message.keypoints, "frame": message.frame or "world"}
        elif message.glove is not None:
            kind, reading = "glove", {"values": message.glove}
        else:
            kind, reading = str(message.device), message.reading or {}
        return kind, device_class(kind).check(reading)

    def solve(message: Message, prepared: _Prepared) -> Message:
        if not isinstance(message, TeleopCommandMessage):  # prepare refused it already
            raise _not_here(message)
        kind, reading = prepared
        if bound is not None:
            sessions.touch(bound)  # streaming on a session keeps it (and its recording) alive
        with stream.lock:
            t, offset = link.clock(message.t, message.base)
            result = stream.read(name, kind, reading, t=message.t, seq=message.seq, clock=t)
            step = link.send(result, t, offset)
        return TeleopStateMessage(
            robot=name, joint_names=link.mapper.joint_names, qpos=[float(x) for x in step.result.qpos],
            master=state_json(step.master), slave=state_json(step.slave), feedback=state_json(step.feedback),
            in_flight=step.in_flight, clock_s=step.t,
        )  # fmt: skip

    try:
        await serve(websocket, prepare=prepare, solve=solve, max_bytes=settings.max_body_bytes)
    finally:
        with anyio.CancelScope(shield=True):
            await run_in_threadpool(link.close)
            await run_in_threadpool(stream.close)  # its own: the bound session's stream stays


def _not_here(message: Message) -> BadMessage:
    return BadMessage(f"type: {message.type!r}; /v1/teleop takes 'teleop' messages")
