"""``POST /v1/exoskeleton``: exoskeleton frames (fingertip poses) → the operator's joint angles through a stored
calibration, and, when asked, a robot's joints from the reconstructed hand (any mapper whose needs it meets)."""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter

from handretarget.human.exoskeleton.reconstruct import Reconstructor
from handretarget.human.hand_model import JOINT_NAMES
from handretarget.server.deps import CalibrationsDep, RobotsDep
from handretarget.server.exo_schemas import ExoFrames, ExoJoints
from handretarget.server.schemas import error_responses

router = APIRouter(prefix="/v1", tags=["exoskeleton"])


@router.post("/exoskeleton", response_model=ExoJoints, responses=error_responses(401, 404, 422))
def reconstruct(body: ExoFrames, store: CalibrationsDep, robots: RobotsDep) -> ExoJoints:
    """Stateless: every frame on its own (a robot's joints from a cold batch solve)."""
    mapper = None if body.robot is None else robots.get(body.robot)
    side: Literal["right", "left"] = "right" if mapper is None else mapper.config.hand
    rec = Reconstructor(store.get(body.calibration), follow=body.follow.model_dump(), side=side)
    out, state = rec.reconstruct(body.poses)
    one = state.single
    answer = {
        "calibration": body.calibration,
        "joint_names": list(JOINT_NAMES),
        "joint_angles": (out.joint_angles[0] if one else out.joint_angles).tolist(),
        "reachable": (out.reachable[0] if one else out.reachable).tolist(),
        "consistent": (out.consistent[0] if one else out.consistent).tolist(),
        "seq": body.seq,
    }
    if mapper is not None:
        q = mapper.retarget_batch(state).qpos
        answer |= {"robot": body.robot, "robot_joint_names": mapper.joint_names, "qpos": (q[0] if one else q).tolist()}
    return ExoJoints(**answer)
