"""``POST /v1/check``: a joint trajectory → the PyBullet check (self-collisions, limits, tracking, contacts)."""

from __future__ import annotations

import numpy as np
from fastapi import APIRouter
from starlette.concurrency import run_in_threadpool

from handretarget.errors import InvalidInput
from handretarget.server.deps import RobotsDep
from handretarget.server.schemas import (
    DEFAULT_ROBOT,
    CheckRequest,
    CheckResponse,
    CollisionOut,
    ContactOut,
    error_responses,
)

router = APIRouter(prefix="/v1", tags=["check"])


@router.post("/check", response_model=CheckResponse, responses=error_responses(401, 404, 413, 422))
async def check(body: CheckRequest, robots: RobotsDep) -> CheckResponse:
    from handretarget.sim.check import check_trajectory  # pybullet prints a banner on import: only when used
    from handretarget.sim.objects import object_spec

    name = body.robot or DEFAULT_ROBOT
    r = robots.get(name)
    lengths = {len(row) for row in body.qpos}
    if lengths != {len(r.joint_names)}:
        raise InvalidInput(f"qpos: rows must hold {len(r.joint_names)} angles for {name}, got {sorted(lengths)}")
    qpos = np.asarray(body.qpos, dtype=np.float64)
    objects = [(object_spec(o.name), np.array(o.position)) for o in body.objects]
    report = await run_in_threadpool(
        check_trajectory, r.config.urdf, r.joint_names, qpos, r.lower, r.upper, r.config.sim, objects,
        held=r.config.held,
    )  # fmt: skip
    summary = report.summary()
    return CheckResponse(
        robot=name,
        frames=summary["frames"],
        self_collision_frames=summary["self_collision_frames"],
        limit_violation_frames=summary["limit_violation_frames"],
        min_limit_margin_rad=summary["min_limit_margin_rad"],
        tracking_error_rad=summary["tracking_error_rad"],
        collisions=[
            CollisionOut(frame=i, link_a=c.link_a, link_b=c.link_b, depth_mm=round(c.depth * 1e3, 3))
            for i, f in enumerate(report.frames)
            for c in f.collisions
        ],
        contacts=[
            ContactOut(
                frame=i,
                object=name,
                link=c.link,
                normal_force_n=round(c.normal_force, 4),
                depth_mm=round(c.depth * 1e3, 3),
            )
            for i, f in enumerate(report.frames)
            for name, found in f.contacts.items()
            for c in found
        ],
    )
