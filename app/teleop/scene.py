"""One side of the teleoperation link: the hand on a moving base above a table with one object.

The master (the operator's predictive display) and the slave (the remote hand) are two such scenes; a
command is applied for one control period (``SimParams.frame_rate``) and the scene answers its state:
joints, the object's lift, the contacts by finger, and the grasp check (``handretarget.sim.grasp_check``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb

from handretarget.sim.contacts import contacts_between
from handretarget.sim.grasp_check import GraspCheck, check_grasp
from handretarget.sim.hand import SimHand
from handretarget.sim.objects import ObjectSpec, Part, spawn_object
from handretarget.sim.params import GraspCheckParams, SimParams

# Palm down: the palm frame's z (its normal, the side the fingers close toward) points at the table.
R_WORLD_PALM = np.diag([1.0, -1.0, -1.0])
# The teleoperation workspace: a 4.5 cm ball, 50 g, under the palm; it fits inside the open three-finger hand
# (its links' inner faces on a 2.7 cm circle), whose straight fingertips end 1.5 cm above the table, below the
# ball's equator.
BALL = ObjectSpec("ball", (Part("sphere", (0.0225,), (0.0, 0.0, 0.0225)),), 0.05, 0.045, 0.0225, friction=1.0)
PALM_HEIGHT_M = 0.125


@dataclass(frozen=True)
class Command:
    """What the operator sends, one per control period."""

    seq: int  # the packet's number, from 0
    t: float  # s, the operator's clock when sent
    qpos: np.ndarray  # (N,) rad, the hand's joints in its config's order
    p_world_base: np.ndarray  # (3,) m, where the moving base pulls the palm


@dataclass(frozen=True)
class SceneState:
    """A scene after a command: what a display shows and what the operator decides on."""

    seq: int  # the command it answers (−1 before any)
    qpos: np.ndarray  # (N,) rad, the joints reached
    lift_m: float  # the object's height above where it started
    fingers_in_contact: int  # robot fingers touching the object
    grasp: GraspCheck  # with F_ext the object's weight: could the fingers' forces alone hold it?


class TeleopScene:
    """Hand (``urdf``, ``joint_names``) with its palm at ``p_world_base``, the object's footprint centre at
    ``object_xy`` on a table at z = 0. ``finger_of_link`` names the robot finger each hand link belongs to;
    ``held``: the config's held joints, fixed in the physics."""

    def __init__(
        self,
        urdf: str | Path,
        joint_names: list[str],
        sim: SimParams,
        spec: ObjectSpec,
        object_xy: tuple[float, float],
        p_world_base: np.ndarray,
        grasp: GraspCheckParams,
        finger_of_link: dict[str, int],
        held: Sequence[str] = (),
    ):
        T_world_base = np.eye(4)
        T_world_base[:3, :3], T_world_base[:3, 3] = R_WORLD_PALM, p_world_base
        self.hand = SimHand(urdf, joint_names, sim, T_world_base=T_world_base, held=held)
        client = self.hand.client
        pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client), physicsClientId=client)
        self.spec, self.grasp_params, self.finger_of_link = spec, grasp, finger_of_link
        self.p_world_base0 = np.array(p_world_base, dtype=np.float64)  # (3,) where the palm starts
        self.body = spawn_object(client, spec, object_xy, 0.0)
        self._steps = max(1, round(1.0 / (sim.frame_rate * sim.timestep)))
        self.hand.reset(np.zeros(len(joint_names)))
        for _ in range(self._steps):  # let the object settle on the table
            pb.stepSimulation(physicsClientId=client)
        self._z0 = self._p_object()[2]

    def _p_object(self) -> np.ndarray:
        return np.array(pb.getBasePositionAndOrientation(self.body, physicsClientId=self.hand.client)[0])

    def apply(self, cmd: Command) -> SceneState:
        """Drive toward the command for one control period, then report."""
        self.hand.move_base(cmd.p_world_base)
        q = self.hand.drive(cmd.qpos, self._steps)
        contacts = contacts_between(self.hand.client, self.hand.body, self.body, self.hand.link_names)
        fingers = {self.finger_of_link.get(c.link) for c in contacts} - {None}
        p_object = self._p_object()
        return SceneState(
            seq=cmd.seq,
            qpos=q,
            lift_m=float(p_object[2] - self._z0),
            fingers_in_contact=len(fingers),
            grasp=check_grasp(contacts, p_object, self.grasp_params, mass_kg=self.spec.mass),
        )

    def close(self) -> None:
        self.hand.close()

    def __enter__(self) -> TeleopScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def finger_links(n_fingers: int = 3) -> dict[str, int]:
    """The three-finger hand's links → their finger (``urdf/make_three_finger.py`` names them)."""
    return {f"finger{k}_{part}": k for k in range(1, n_fingers + 1) for part in ("link1", "link2", "link3", "tip")}


def workspace(mapper, object_xy: tuple[float, float] = (0.0, 0.0)) -> TeleopScene:
    """The three-finger hand palm down at ``PALM_HEIGHT_M`` over the ball at ``object_xy``."""
    return TeleopScene(
        mapper.config.urdf, mapper.joint_names, mapper.config.sim, BALL, object_xy,
        np.array([0.0, 0.0, PALM_HEIGHT_M]), mapper.config.grasp, finger_links(), mapper.config.held,
    )  # fmt: skip
