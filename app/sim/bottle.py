"""The bottle-cap scene: a bottle fixed in the world (held by another arm's gripper, in the real task) whose cap
turns about the bottle's axis against friction.

The cap is a cylinder on a revolute joint (no threads: it turns but never rises, so "lifted off" never
happens here; success is the turned angle). Its friction is a velocity motor with target 0 whose force
limit is the friction torque: the cap stays put until the fingers' friction on its rim exceeds that torque,
then slides with that torque against it (Coulomb, without stiction's extra break-away torque).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as pb


@dataclass(frozen=True)
class BottleSpec:
    body_radius: float = 0.0325  # m, a 0.5 l water bottle
    body_height: float = 0.17
    neck_radius: float = 0.012
    neck_height: float = 0.012
    cap_radius: float = 0.018  # a 3.6 cm cap: the sport caps of such bottles
    cap_height: float = 0.022
    cap_mass: float = 0.01  # kg
    # kg·m² about the axis: 60× a 10 g cap's own, because at its own the friction motor fails (a 0.3 N·m
    # friction then held against 50 N·m, 0.01 N·m gave way to 0.02: PyBullet's solver, not physics)
    cap_inertia: float = 1e-4
    # N·m to turn a cap that has been opened once, and the grip of ridged plastic under rubber pads
    friction_torque: float = 0.1
    cap_friction: float = 1.0
    # N/m, N·s/m: the fingertips' rubber gives a few millimetres, so a squeeze sets a grip force instead of
    # stalling the finger motors against a rigid rim
    contact_stiffness: float = 1000.0
    contact_damping: float = 20.0

    @property
    def cap_centre_height(self) -> float:
        """m above the bottle's foot, to the middle of the cap."""
        return self.body_height + self.neck_height + self.cap_height / 2


_COLOUR = {"body": [0.6, 0.8, 0.95, 1.0], "cap": [0.2, 0.45, 0.85, 1.0]}


class Bottle:
    """One bottle in ``client`` with its foot's centre at ``p_world_foot`` (3,), upright; the cap's angle
    counts up when it turns counter-clockwise seen from above, the way a right-hand thread unscrews."""

    def __init__(self, client: int, p_world_foot: np.ndarray, spec: BottleSpec = BottleSpec()):  # noqa: B008
        self.client, self.spec = client, spec
        s = spec
        body_parts = [  # (radius, length, centre height)
            (s.body_radius, s.body_height, s.body_height / 2),
            (s.neck_radius, s.neck_height, s.body_height + s.neck_height / 2),
        ]
        shapes = [pb.GEOM_CYLINDER] * len(body_parts)
        radii, lengths = [r for r, _, _ in body_parts], [h for _, h, _ in body_parts]
        frames = [[0.0, 0.0, z] for _, _, z in body_parts]
        body = pb.createCollisionShapeArray(
            shapes, radii=radii, lengths=lengths, collisionFramePositions=frames, physicsClientId=client
        )
        body_visual = pb.createVisualShapeArray(
            shapes, radii=radii, lengths=lengths, visualFramePositions=frames,
            rgbaColors=[_COLOUR["body"]] * len(body_parts), physicsClientId=client,
        )  # fmt: skip
        cap = pb.createCollisionShape(
            pb.GEOM_CYLINDER, radius=s.cap_radius, height=s.cap_height, physicsClientId=client
        )
        cap_visual = pb.createVisualShape(
            pb.GEOM_CYLINDER, radius=s.cap_radius, length=s.cap_height, rgbaColor=_COLOUR["cap"],
            physicsClientId=client,
        )  # fmt: skip
        self.body = pb.createMultiBody(
            0.0, body, body_visual, basePosition=[float(x) for x in p_world_foot],
            linkMasses=[s.cap_mass], linkCollisionShapeIndices=[cap], linkVisualShapeIndices=[cap_visual],
            linkPositions=[[0.0, 0.0, s.cap_centre_height]], linkOrientations=[[0.0, 0.0, 0.0, 1.0]],
            linkInertialFramePositions=[[0.0, 0.0, 0.0]], linkInertialFrameOrientations=[[0.0, 0.0, 0.0, 1.0]],
            linkParentIndices=[0], linkJointTypes=[pb.JOINT_REVOLUTE], linkJointAxis=[[0.0, 0.0, 1.0]],
            physicsClientId=client,
        )  # fmt: skip
        self.cap_link = 0
        pb.changeDynamics(self.body, -1, lateralFriction=0.5, physicsClientId=client)
        pb.changeDynamics(
            self.body, self.cap_link, lateralFriction=s.cap_friction, localInertiaDiagonal=[s.cap_inertia] * 3,
            contactStiffness=s.contact_stiffness, contactDamping=s.contact_damping, physicsClientId=client,
        )  # fmt: skip
        pb.setJointMotorControl2(
            self.body, self.cap_link, pb.VELOCITY_CONTROL, targetVelocity=0.0, force=s.friction_torque,
            physicsClientId=client,
        )  # fmt: skip
        self.p_world_cap = np.asarray(p_world_foot, dtype=np.float64) + [0.0, 0.0, s.cap_centre_height]

    def cap_angle(self) -> float:
        """rad turned since the start, unwrapped (PyBullet's revolute position is not wrapped)."""
        return float(pb.getJointState(self.body, self.cap_link, physicsClientId=self.client)[0])
