"""``/v1/exoskeleton`` (WebSocket): exoskeleton frames in, the operator's joint angles out — and the robot's
joints when ``?robot=`` names one, solved on this connection's streaming session. With the server's
``udp_port`` set the joint angles also go out over UDP at ``udp_rate_hz`` (``app/teleop/udp.py``'s layouts,
the human hand's 20 joint names).

Query: ``calibration`` (required), ``robot``, ``token``.
"""

from __future__ import annotations

import anyio
from fastapi import APIRouter, WebSocket
from starlette.concurrency import run_in_threadpool

from app.errors import RetargetError
from app.human.exoskeleton.reconstruct import Reconstructor
from app.human.hand_model import JOINT_NAMES
from app.server.deps import CalibrationsDep, RobotsDep, SettingsDep, check_token
from app.server.errors import BadMessage, error_response
from app.server.messages import INCOMING, ExoMessage, HumanJointsMessage, ImageMessage, error_reply
from app.server.queries import ExoQuery, parse_query
from app.server.transport import Message, pump
from app.teleop.udp import UdpSender

router = APIRouter()


@router.websocket("/v1/exoskeleton")
async def exo_stream(websocket: WebSocket, settings: SettingsDep, robots: RobotsDep, store: CalibrationsDep) -> None:
    try:
        check_token(settings, websocket, allow_query=True)
        q = parse_query(ExoQuery, websocket.query_params)
        mapper = None if q.robot is None else await run_in_threadpool(robots.get, robots.check(q.robot))
        calibration = await run_in_threadpool(store.get, q.calibration)
    except RetargetError as exc:  # refused before the handshake: an HTTP answer with the usual error body
        await websocket.send_denial_response(error_response(exc))
        return
    reconstructor = Reconstructor(calibration, side="right" if mapper is None else mapper.config.hand)
    session = None if mapper is None else mapper.new_session()
    udp = None
    if settings.udp_port is not None:
        udp = UdpSender(list(JOINT_NAMES), settings.udp_host, settings.udp_port, settings.udp_rate_hz,
                        settings.udp_format)  # fmt: skip
    await websocket.accept()

    def prepare(message: Message):
        if not isinstance(message, ExoMessage):
            raise BadMessage(f"type: {message.type!r}; /v1/exoskeleton takes 'exo' messages")
        return None

    def solve(message: ExoMessage, _) -> Message:
        state = reconstructor.state(message.poses)
        out = reconstructor.joint_angles(state.T_device_tips)
        angles = out.joint_angles[0]
        if udp is not None:
            udp.update(message.seq or 0, 0.0 if message.t is None else message.t, angles)
        robot = None if session is None else session.retarget(state, timestamp=message.t)
        return HumanJointsMessage(
            joint_names=list(JOINT_NAMES), joint_angles=angles.tolist(), reachable=out.reachable[0].tolist(),
            robot=None if robot is None else q.robot, qpos=None if robot is None else robot.qpos.tolist(),
        )  # fmt: skip

    try:
        await pump(
            websocket, incoming=INCOMING, binary=ImageMessage, prepare=prepare, solve=solve, on_error=error_reply,
            max_bytes=settings.max_body_bytes,
        )  # fmt: skip
    finally:
        if udp is not None:
            with anyio.CancelScope(shield=True):
                await run_in_threadpool(udp.close)
