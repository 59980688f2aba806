"""``/v1/exoskeleton`` (WebSocket): exoskeleton frames in, the operator's joint angles out — and the robot's
joints when ``?robot=`` names one, solved on this connection's streaming session, or on an HTTP session's with
``?session=`` (and written, fingertip poses and command, to the session's recording before the answer goes
out, while it records). With the server's ``udp_port`` set the joint angles also go out over UDP at
``udp_rate_hz`` (``app/teleop/udp.py``'s layouts, the human hand's 20 joint names).

Without ``?calibration=`` the connection first records: each ``exo`` frame is kept (answered ``recorded``)
until an ``exo_calibrate`` message arc-fits each finger over the recorded frames, stores the calibration and
switches the connection to it. Recording and calibrating happen as messages arrive, so the latest-wins buffer
that may skip answers never skips a recorded frame or a calibration.

Query: ``calibration``, ``robot``, ``session``, ``ring`` and ``little`` (what they follow, default middle),
``token``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import anyio
import numpy as np
from fastapi import APIRouter, WebSocket
from starlette.concurrency import run_in_threadpool

from handretarget.errors import InvalidInput, RetargetError
from handretarget.human.exoskeleton.calibration import arcs_of, calibrate
from handretarget.human.exoskeleton.reconstruct import Reconstructor, read_poses
from handretarget.human.hand_model import JOINT_NAMES
from handretarget.record import HumanInput
from handretarget.server.deps import (
    CalibrationsDep,
    DetectorsDep,
    RobotsDep,
    SessionsDep,
    SettingsDep,
    ViewerDep,
    accepted_subprotocol,
)
from handretarget.server.errors import BadMessage, error_response
from handretarget.server.exo_schemas import MAX_SWEEP_POINTS
from handretarget.server.messages import (
    CalibrationMessage,
    ExoCalibrateMessage,
    ExoMessage,
    HumanJointsMessage,
    RecordedMessage,
    serve,
)
from handretarget.server.queries import ExoQuery, parse_query
from handretarget.server.sessions import server_stream
from handretarget.server.transport import Message
from handretarget.stream import Stream
from handretarget.teleop.udp import UdpSender

router = APIRouter()


@dataclass(frozen=True)
class _Calibrated:
    """The calibration frames are reconstructed with: its stored id and its reconstructor."""

    id: str
    reconstructor: Reconstructor


@router.websocket("/v1/exoskeleton")
async def exo_stream(
    websocket: WebSocket,
    settings: SettingsDep,
    robots: RobotsDep,
    store: CalibrationsDep,
    sessions: SessionsDep,
    detectors: DetectorsDep,
    viewer: ViewerDep,
) -> None:
    try:
        q = parse_query(ExoQuery, websocket.query_params)
        bound, robot_name = None, q.robot
        if q.session is not None:
            bound, robot_name = await run_in_threadpool(sessions.resolve, q.session, q.robot)
        mapper = None if robot_name is None else await run_in_threadpool(robots.get, robot_name)
        calibration = None if q.calibration is None else await run_in_threadpool(store.get, q.calibration)
    except RetargetError as exc:  # refused before the handshake: an HTTP answer with the usual error body
        await websocket.send_denial_response(error_response(exc))
        return
    side: Literal["right", "left"] = "right" if mapper is None else mapper.config.hand
    follow = {"ring": q.ring, "little": q.little}
    current: _Calibrated | None = None  # changed by exo_calibrate; a frame takes the one current as it arrives
    if q.calibration is not None and calibration is not None:
        current = _Calibrated(q.calibration, Reconstructor(calibration, follow=follow, side=side))
    recorded: list[np.ndarray] = []
    stream = None  # the robot's: the bound session's, or one of this connection's own
    if mapper is not None:
        stream = bound.stream if bound is not None else server_stream(
            robots, detectors, devices=sessions.devices,
            viewer=viewer, label=f"exoskeleton {id(websocket) % 10**6:06d}"
        )
    udp = None
    if settings.udp_port is not None:
        udp = UdpSender(list(JOINT_NAMES), settings.udp_host, settings.udp_port, settings.udp_rate_hz,
                        settings.udp_format)  # fmt: skip
    try:
        await websocket.accept(subprotocol=accepted_subprotocol(websocket))
    except BaseException:  # a client gone before the handshake: release what was made for it
        with anyio.CancelScope(shield=True):
            await run_in_threadpool(_release, udp, None if bound is not None else stream)
        raise

    def calibrate_recorded(message: ExoCalibrateMessage) -> CalibrationMessage:
        nonlocal current
        if len(recorded) < 5:
            raise InvalidInput(f"exo_calibrate: {len(recorded)} frames recorded; send the sweep's exo frames first")
        frames = np.stack(recorded)  # (N, 3, 4, 4)
        cal = calibrate(arcs_of(frames), operator=message.operator)
        calibration_id = store.save(cal)
        recorded.clear()
        current = _Calibrated(calibration_id, Reconstructor(cal, follow=follow, side=side))
        body = cal.to_json()
        return CalibrationMessage(id=calibration_id, operator=body["operator"], fingers=body["fingers"])

    def prepare(message: Message) -> Message | _Calibrated:
        """On the event loop, so nothing recorded is skipped: record or calibrate (and the answer is made
        here), or pass a frame on with the calibration it is reconstructed with."""
        if isinstance(message, ExoCalibrateMessage):
            return calibrate_recorded(message)
        if not isinstance(message, ExoMessage):
            raise _not_here(message)
        if current is not None:
            return current
        if len(recorded) >= MAX_SWEEP_POINTS:
            raise InvalidInput(f"exo: {MAX_SWEEP_POINTS} frames recorded, the most a calibration takes")
        recorded.append(read_poses(message.poses)[0][0])
        return RecordedMessage(frames=len(recorded))

    def solve(message: Message, prepared: Message | _Calibrated) -> Message:
        if isinstance(prepared, Message):
            return prepared
        if not isinstance(message, ExoMessage):  # prepare refused it already
            raise _not_here(message)
        out, hand = prepared.reconstructor.reconstruct(message.poses)
        angles = out.joint_angles[0]
        if udp is not None:
            udp.update(message.seq or 0, 0.0 if message.t is None else message.t, angles)
        robot = None
        if stream is not None and robot_name is not None:
            if bound is not None:
                sessions.touch(bound)  # streaming on a session keeps it (and its recording) alive
            poses = HumanInput(kind="exo_poses", values=read_poses(message.poses)[0][0], frame="world")
            robot = stream.solve(robot_name, hand, human=poses, t=message.t, seq=message.seq)
        return HumanJointsMessage(
            calibration=prepared.id, joint_names=list(JOINT_NAMES), joint_angles=angles.tolist(),
            reachable=out.reachable[0].tolist(), consistent=out.consistent[0].tolist(),
            robot=None if robot is None else robot_name,
            qpos=None if robot is None else robot.qpos.tolist(),
        )  # fmt: skip

    try:
        await serve(websocket, prepare=prepare, solve=solve, max_bytes=settings.max_body_bytes)
    finally:
        with anyio.CancelScope(shield=True):
            await run_in_threadpool(_release, udp, None if bound is not None else stream)


def _not_here(message: Message) -> BadMessage:
    return BadMessage(f"type: {message.type!r}; /v1/exoskeleton takes 'exo' and 'exo_calibrate' messages")


def _release(udp: UdpSender | None, stream: Stream | None) -> None:
    """The connection's UDP sender and its own stream (not a bound session's), the stream whatever the sender does."""
    try:
        if udp is not None:
            udp.close()
    finally:
        if stream is not None:
            stream.close()
