"""``GET /v1/robots``: the configs in ``models/``, their joint order and limits; those that cannot be built here
(a URDF the user brings that the server lacks, or another version of it) are listed apart, each with why."""

from __future__ import annotations

from fastapi import APIRouter

from handretarget.errors import ConfigError
from handretarget.server.deps import RobotsDep
from handretarget.server.schemas import DEFAULT_ROBOT, JointInfo, RobotInfo, RobotsResponse, error_responses

router = APIRouter(prefix="/v1", tags=["robots"])


@router.get("/robots", response_model=RobotsResponse, responses=error_responses(401, 422))
def list_robots(robots: RobotsDep) -> RobotsResponse:
    infos, unavailable = [], {}
    for name in robots.names():
        try:
            r = robots.get(name)
        except ConfigError as exc:  # a URDF the user brings that is not there, or is not the one the config wants
            unavailable[name] = str(exc)
            continue
        joints = [
            JointInfo(name=n, lower=float(lo), upper=float(hi))
            for n, lo, hi in zip(r.joint_names, r.lower, r.upper, strict=True)
        ]
        infos.append(RobotInfo(name=name, hand=r.config.hand, joint_names=r.joint_names, joints=joints))
    return RobotsResponse(default=DEFAULT_ROBOT, robots=infos, unavailable=unavailable)
