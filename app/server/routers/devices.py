"""``GET /v1/devices``: the input devices the service reads and the fields of one reading of each;
``POST /v1/hand``: one reading → the robot's command, stateless (cold) or on a session's stream (warm start,
filter, recording) — the REST twin of the WebSocket's ``hand`` message."""

from __future__ import annotations

from fastapi import APIRouter

from handretarget.human.devices import DEVICES, open_device
from handretarget.server import wire
from handretarget.server.deps import RobotsDep, SessionsDep
from handretarget.server.schemas import DevicesResponse, HandRequest, error_responses
from handretarget.server.wire import CommandOut

router = APIRouter(prefix="/v1", tags=["devices"])


@router.get("/devices", response_model=DevicesResponse, responses=error_responses(401))
def list_devices() -> DevicesResponse:
    return DevicesResponse(devices={kind: cls.Fields.model_json_schema() for kind, cls in DEVICES.items()})


@router.post("/hand", response_model=CommandOut, responses=error_responses(401, 404, 409, 422))
def post_hand(body: HandRequest, robots: RobotsDep, sessions: SessionsDep) -> CommandOut:
    """A sync route: FastAPI runs it in its thread pool, off the event loop."""
    bound, robot = sessions.resolve(body.session, body.robot)
    if bound is not None:
        res = bound.stream.read(robot, body.device, body.reading, t=body.t, seq=body.seq)
    else:
        mapper = robots.get(robot)
        reading = open_device(body.device, mapper.config.hand, sessions.devices).read(body.reading)
        res = mapper.retarget_batch(reading.hand, frame=reading.frame).frame(0)
    return wire.command(CommandOut, robot, robots.get(robot).joint_names, res, seq=body.seq, session=body.session)
