"""``POST /v1/retarget``: keypoints → joints, stateless (cold, independent frames) or on a session."""

from __future__ import annotations

from fastapi import APIRouter

from handretarget.server import pipeline, wire
from handretarget.server.deps import RobotsDep, SessionsDep, SettingsDep
from handretarget.server.schemas import RetargetRequest, error_responses
from handretarget.server.wire import CommandOut

router = APIRouter(prefix="/v1", tags=["retarget"])


@router.post("/retarget", response_model=CommandOut, responses=error_responses(401, 404, 409, 413, 422))
def retarget(
    body: RetargetRequest, robots: RobotsDep, sessions: SessionsDep, settings: SettingsDep
) -> CommandOut:
    """A sync route: FastAPI runs it in its thread pool, off the event loop (the solver releases the GIL)."""
    bound, robot = sessions.resolve(body.session, body.robot)
    res = pipeline.retarget_keypoints(
        robots,
        None if bound is None else bound.stream,
        robot,
        body.keypoints,
        frame=body.frame,
        landmarks=body.landmarks,
        image_size=body.image_size,
        t=body.t,
        seq=body.seq,
        max_frames=settings.max_batch_frames,
    )
    return wire.command(CommandOut, robot, robots.get(robot).joint_names, res, seq=body.seq, session=body.session)
