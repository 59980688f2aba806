"""``/v1/teleop``: a teleoperation session on the WebSocket — the hand (keypoints or glove values) in, the
command, the predictive display, the delayed remote hand and the operator's delayed feedback out.

Query: ``TeleopQuery``'s parameters (``robot``: a config with a ``grasp:`` section, default ``three_finger``;
``display``; ``delay_s``; ``seed``), and ``token``. With the server's ``udp_port`` set, the commands the
remote hand executes also go out over UDP.
"""

from __future__ import annotations

import logging

import anyio
from fastapi import APIRouter, WebSocket
from starlette.concurrency import run_in_threadpool

from app.errors import InvalidInput, RetargetError
from app.human.glove import Glove, GloveCalibration
from app.human.hand_model import HandShape, HumanHandModel
from app.server.deps import RobotsDep, SettingsDep, accepted_subprotocol, check_token
from app.server.errors import BadMessage, error_response
from app.server.messages import TeleopCommandMessage, TeleopStateMessage, serve
from app.server.queries import TeleopQuery, parse_query
from app.server.transport import Message
from app.teleop.delay import DelayParams
from app.teleop.session import TeleopSession, state_json
from app.teleop.udp import UdpSender

log = logging.getLogger(__name__)
router = APIRouter()


def _session(settings, robots, query: TeleopQuery) -> tuple[str, TeleopSession, Glove]:
    """Build the session (PyBullet scenes: in a worker thread); InvalidInput for a robot the scenes cannot
    hold. What was built is closed again if a later part fails."""
    name = robots.check(query.robot)
    mapper = robots.get(name)
    if getattr(mapper.config, "grasp", None) is None:  # the scenes' contact forces and stability thresholds
        raise InvalidInput(
            f"robot: {name!r} is not a config with a grasp: section (a three-finger teleop config such as "
            "three_finger); the teleop scene needs one"
        )
    delay = DelayParams(constant_s=query.delay_s, seed=query.seed)  # InvalidInput naming a bad value
    glove = Glove(GloveCalibration.load(settings.glove), HumanHandModel(HandShape(side=mapper.config.hand)))
    udp = None
    if settings.udp_port is not None:
        udp = UdpSender(
            mapper.joint_names, settings.udp_host, settings.udp_port, settings.udp_rate_hz, settings.udp_format
        )
    try:
        return name, TeleopSession(mapper, delay, display=query.display, udp=udp), glove
    except BaseException:
        if udp is not None:
            udp.close()
        raise


@router.websocket("/v1/teleop")
async def teleop(websocket: WebSocket, settings: SettingsDep, robots: RobotsDep) -> None:
    try:
        check_token(settings, websocket, allow_query=True)
        query = parse_query(TeleopQuery, websocket.query_params)
        name, session, glove = await run_in_threadpool(_session, settings, robots, query)
    except RetargetError as exc:
        await websocket.send_denial_response(error_response(exc))
        return
    try:
        await websocket.accept(subprotocol=accepted_subprotocol(websocket))
    except BaseException:
        with anyio.CancelScope(shield=True):
            await run_in_threadpool(session.close)
        raise

    def prepare(message: Message):
        """On the event loop: the hand (keypoints, or a glove's HandState) and its frame (the message's fields are
        validated already; what is left is the one choice of input a schema cannot say)."""
        if not isinstance(message, TeleopCommandMessage):
            raise BadMessage(f"type: {message.type!r}; /v1/teleop takes 'teleop' messages")
        if (message.keypoints is None) == (message.glove is None):
            raise InvalidInput("teleop message: give exactly one of keypoints (21, 3) or glove (18 raw values)")
        if message.glove is not None:
            return glove.state(message.glove), "wrist"  # joint angles and the keypoints they give
        return message.keypoints, message.frame or "world"

    def solve(message: TeleopCommandMessage, payload) -> Message:
        hand, frame = payload
        step = session.step(hand, frame=frame, t=message.t, base=message.base)
        return TeleopStateMessage(
            robot=name, joint_names=session.mapper.joint_names, qpos=[float(x) for x in step.qpos],
            master=state_json(step.master), slave=state_json(step.slave), feedback=state_json(step.feedback),
            in_flight=step.in_flight, clock_s=step.t,
        )  # fmt: skip

    try:
        await serve(websocket, prepare=prepare, solve=solve, max_bytes=settings.max_body_bytes)
    finally:
        with anyio.CancelScope(shield=True):
            await run_in_threadpool(session.close)
