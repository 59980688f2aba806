"""``/v1/teleop``: a teleoperation session on the WebSocket — the hand (keypoints or glove values) in, the
command, the predictive display, the delayed remote hand and the operator's delayed feedback out.

Query: ``robot`` (a ``mapper: five_to_three`` config, default ``three_finger``), ``display`` (default true:
the local predictive simulation), ``delay_s`` (the constant part T_m, default 3), ``seed`` (the jitter's),
``token``. With the server's ``udp_port`` set, the commands the remote hand executes also go out over UDP.
"""

from __future__ import annotations

import logging

import anyio
from fastapi import APIRouter, WebSocket
from starlette.concurrency import run_in_threadpool

from app.errors import InvalidInput, RetargetError
from app.human.glove import Glove, GloveCalibration
from app.human.hand_model import HandShape, HumanHandModel
from app.human.keypoints import as_keypoints
from app.retarget.five_to_three import FiveToThree
from app.server.deps import RobotsDep, SettingsDep, check_token
from app.server.errors import BadMessage, describe, error_response
from app.server.schemas import MAX_COORDINATE
from app.server.transport import ErrorMessage, Message, TeleopCommandMessage, TeleopStateMessage, pump
from app.teleop.delay import DelayParams
from app.teleop.session import TeleopSession, state_json
from app.teleop.udp import UdpSender

log = logging.getLogger(__name__)
router = APIRouter()
FRAMES = ("world", "wrist")


def _session(settings, robots, query) -> tuple[str, TeleopSession, Glove]:
    """Build the session (PyBullet scenes: in a worker thread); InvalidInput for a bad query. What was built
    is closed again if a later part fails."""
    name = robots.check(query.get("robot") or "three_finger")
    mapper = robots.get(name)
    if not isinstance(mapper, FiveToThree):
        raise InvalidInput(f"robot: {name!r} is not a five-to-three (three-finger) config; the teleop scene needs one")
    try:
        delay = DelayParams(constant_s=float(query.get("delay_s", 3.0)), seed=int(query.get("seed", 0)))
    except ValueError as exc:
        raise InvalidInput(f"delay_s, seed: {exc}") from None
    display = (query.get("display") or "true").lower() not in ("0", "false", "no")
    glove = Glove(GloveCalibration.load(settings.glove), HumanHandModel(HandShape(side=mapper.config.hand)))
    udp = None
    if settings.udp_port is not None:
        udp = UdpSender(
            mapper.joint_names, settings.udp_host, settings.udp_port, settings.udp_rate_hz, settings.udp_format
        )
    try:
        return name, TeleopSession(mapper, delay, display=display, udp=udp), glove
    except BaseException:
        if udp is not None:
            udp.close()
        raise


@router.websocket("/v1/teleop")
async def teleop(websocket: WebSocket, settings: SettingsDep, robots: RobotsDep) -> None:
    try:
        check_token(settings, websocket, allow_query=True)
        name, session, glove = await run_in_threadpool(_session, settings, robots, websocket.query_params)
    except RetargetError as exc:
        await websocket.send_denial_response(error_response(exc))
        return
    try:
        await websocket.accept()
    except BaseException:
        with anyio.CancelScope(shield=True):
            await run_in_threadpool(session.close)
        raise

    def prepare(message: Message):
        """On the event loop: the hand as (21, 3) keypoints and their frame, checked."""
        if not isinstance(message, TeleopCommandMessage):
            raise BadMessage(f"type: {message.type!r}; /v1/teleop takes 'teleop' messages")
        if (message.keypoints is None) == (message.glove is None):
            raise InvalidInput("teleop message: give exactly one of keypoints (21, 3) or glove (18 raw values)")
        if message.glove is not None:
            return glove.keypoints(message.glove), "wrist"  # the hand model's wrist frame
        p, single = as_keypoints(message.keypoints)
        if not single or abs(p).max() > MAX_COORDINATE:
            raise InvalidInput(f"keypoints: one hand (21, 3) within ±{MAX_COORDINATE:g}, got {p.shape}")
        frame = message.frame or "world"
        if frame not in FRAMES:
            raise InvalidInput(f"frame: {frame!r} is not one of {list(FRAMES)}")
        return p[0], frame

    def solve(message: TeleopCommandMessage, payload) -> Message:
        keypoints, frame = payload
        step = session.step(keypoints, frame=frame, t=message.t, base=message.base)
        return TeleopStateMessage(
            robot=name, joint_names=session.mapper.joint_names, qpos=[float(x) for x in step.qpos],
            master=state_json(step.master), slave=state_json(step.slave), feedback=state_json(step.feedback),
            in_flight=step.in_flight, clock_s=step.t,
        )  # fmt: skip

    def on_error(exc: BaseException) -> ErrorMessage:
        return ErrorMessage(error=describe(exc).body()["error"])

    try:
        await pump(websocket, prepare=prepare, solve=solve, on_error=on_error, max_bytes=settings.max_body_bytes)
    finally:
        with anyio.CancelScope(shield=True):
            await run_in_threadpool(session.close)
