"""A robot hand in its own PyBullet DIRECT client: joints by name, position control, self-collision queries."""

from __future__ import annotations

import difflib
import logging
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb
from scipy.spatial.transform import Rotation

from handretarget.errors import ConfigError
from handretarget.robot.urdf import links_without_inertial, mimic_couplings, read_urdf
from handretarget.sim.loadable_urdf import loadable_urdf
from handretarget.sim.params import SimParams
from handretarget.sim.pybullet_output import c_output_to_stderr, pybullet_cause

log = logging.getLogger(__name__)


def _quaternion(R: np.ndarray) -> list[float]:
    """(3, 3) rotation → PyBullet's (x, y, z, w)."""
    return Rotation.from_matrix(R).as_quat().tolist()


def _mesh_pad(p_link_vertices: np.ndarray) -> tuple[np.ndarray, float]:
    """A fingertip mesh (V, 3) in its link frame, whose frame sits at the fingertip (the URDF convention of a
    tip link) → the sphere its end rounds into: the radius half the mesh's narrower width across the finger,
    the centre that far back from the end, on the mesh's axis. The finger's direction is the box axis closest
    to the line from the mesh's middle to the link origin."""
    lo, hi = p_link_vertices.min(axis=0), p_link_vertices.max(axis=0)
    middle = 0.5 * (lo + hi)
    toward_tip = -middle if np.linalg.norm(middle) > 1e-9 else np.array([0.0, 0.0, 1.0])
    axis = int(np.argmax(np.abs(toward_tip)))
    across = [a for a in range(3) if a != axis]
    radius = 0.5 * float(min(hi[across] - lo[across]))
    centre = middle.copy()
    centre[axis] = hi[axis] - radius if toward_tip[axis] > 0 else lo[axis] + radius
    return centre, radius


@dataclass(frozen=True)
class Collision:
    link_a: str
    link_b: str
    depth: float  # metres of penetration (positive), or how close within the margin (negative)


class SimHand:
    """One hand in a private physics client (no window). Close it, or use it as a context.

    Without ``T_world_base`` the base is fixed at the origin and there is no gravity (a check of joint
    commands). With it, the hand is a free body held by a stiff fixed constraint at that pose, under
    gravity, and ``move_base`` drags it: a simple moving base for grasping, whose contacts push back.
    PyBullet loads the URDF as ``loadable_urdf`` writes it: meshes it can read, ``held`` joints fixed at 0.
    """

    def __init__(
        self,
        urdf: str | Path,
        joint_names: Sequence[str],
        params: SimParams | None = None,
        T_world_base: np.ndarray | None = None,
        held: Sequence[str] = (),
    ):
        self.params = params = params or SimParams()
        self._client: int | None = None
        both = [j for j in held if j in joint_names]
        if both:
            raise ConfigError(f"held: {both} are also in joint_names; a joint is either driven or held")
        loadable = loadable_urdf(urdf, held)
        self._client = pb.connect(pb.DIRECT)
        pb.setTimeStep(params.timestep, physicsClientId=self.client)
        flags = pb.URDF_USE_SELF_COLLISION | pb.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
        self._base_constraint: int | None = None
        pose = {}
        if T_world_base is not None:
            pb.setGravity(0.0, 0.0, -9.81, physicsClientId=self.client)
            self._q_world_base = _quaternion(T_world_base[:3, :3])
            pose = {"basePosition": T_world_base[:3, 3].tolist(), "baseOrientation": self._q_world_base}
        printed: list[str] = []
        try:
            with c_output_to_stderr(printed):
                self.body = pb.loadURDF(
                    str(loadable.path), useFixedBase=T_world_base is None, flags=flags, physicsClientId=self.client,
                    **pose,
                )  # fmt: skip
        except pb.error as exc:
            self.close()
            raise ConfigError(
                f"urdf {str(urdf)!r}: PyBullet could not load it: {pybullet_cause(''.join(printed))} (it read "
                f"{loadable.path}, the copy written for it)"
            ) from exc
        n = pb.getNumJoints(self.body, physicsClientId=self.client)
        infos = [pb.getJointInfo(self.body, j, physicsClientId=self.client) for j in range(n)]
        by_name = {info[1].decode(): info[0] for info in infos}
        missing = [j for j in joint_names if j not in by_name]
        if missing:
            self.close()
            raise ConfigError(f"joint_names: {missing} not in {urdf}")
        self.joint_names = list(joint_names)
        self.joint_index = [by_name[j] for j in joint_names]
        # mimic joints (not ``held``) follow their joint here as in the solver: value = mult·q[col] + offset
        couplings = mimic_couplings(read_urdf(urdf)[2], joint_names, held)
        self._follower_index = [by_name[c.joint] for c in couplings]
        self._follower_col = np.array([self.joint_names.index(c.driver) for c in couplings], dtype=np.int64)
        self._follower_mult = np.array([c.mult for c in couplings])
        self._follower_offset = np.array([c.offset for c in couplings])
        self.link_names = {-1: pb.getBodyInfo(self.body, physicsClientId=self.client)[0].decode()}
        self.link_names.update({info[0]: info[12].decode() for info in infos})
        self._link_index_of = {name: i for i, name in self.link_names.items()}
        parent = {info[0]: info[16] for info in infos}
        has_shape = [j for j in [-1, *range(n)] if pb.getCollisionShapeData(self.body, j, physicsClientId=self.client)]
        ignored = self._ignored_pairs(urdf, params.ignore_collisions)
        # pairs joined by a joint touch by construction, the ignored ones are said to; every other is a candidate
        self.pairs = [
            (a, b)
            for i, a in enumerate(has_shape)
            for b in has_shape[i + 1 :]
            if parent.get(b) != a and parent.get(a) != b and frozenset((a, b)) not in ignored
        ]
        for a, b in ignored:  # nor do they push each other apart in the physics
            pb.setCollisionFilterPair(self.body, self.body, a, b, 0, physicsClientId=self.client)
        light = links_without_inertial(urdf)
        if light:
            names = ", ".join(light[:4]) + (" …" if len(light) > 4 else "")
            log.warning("%s: %d link(s) without <inertial> (%s): given %g kg each, not PyBullet's 1 kg", urdf,
                        len(light), names, params.missing_link_mass)  # fmt: skip
            inertia = 0.4 * params.missing_link_mass * 0.01**2
            for name in light:
                if name in self._link_index_of:
                    pb.changeDynamics(self.body, self._link_index_of[name], mass=params.missing_link_mass,
                                      localInertiaDiagonal=[inertia] * 3, physicsClientId=self.client)  # fmt: skip
        for j in self.joint_index + self._follower_index:  # default velocity motors would fight position control
            pb.setJointMotorControl2(self.body, j, pb.VELOCITY_CONTROL, force=0.0, physicsClientId=self.client)
        if T_world_base is not None:
            for link in self.link_names:
                pb.changeDynamics(self.body, link, lateralFriction=params.friction, physicsClientId=self.client)
            self._base_constraint = pb.createConstraint(
                self.body, -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pose["basePosition"],
                childFrameOrientation=self._q_world_base, physicsClientId=self.client,
            )  # fmt: skip

    @classmethod
    def from_config(cls, config, **kwargs) -> SimHand:
        """The hand of a robot config: its URDF, joints, held joints and ``sim:`` settings (``params=``
        replaces those); other ``kwargs`` as ``SimHand``'s (``T_world_base``)."""
        kwargs.setdefault("params", config.sim)
        return cls(config.urdf, config.joint_names, held=config.held, **kwargs)

    def _ignored_pairs(self, urdf, pairs: Sequence[tuple[str, str]]) -> set[frozenset[int]]:
        """``sim.ignore_collisions`` as pairs of link indices; ConfigError naming links the hand lacks."""
        unknown = list(dict.fromkeys(name for pair in pairs for name in pair if name not in self._link_index_of))
        if unknown:
            self.close()
            close = {name: difflib.get_close_matches(name, list(self._link_index_of), n=3) for name in unknown}
            hints = "; ".join(f"{name!r}: close are {near}" for name, near in close.items() if near)
            raise ConfigError(
                f"sim.ignore_collisions: links {unknown} are not in {urdf}" + (f" ({hints})" if hints else "")
                + f"; its links: {sorted(self._link_index_of)}"
            )  # fmt: skip
        return {frozenset((self._link_index_of[a], self._link_index_of[b])) for a, b in pairs}

    def move_base(self, p_world_base: np.ndarray) -> None:
        """Where the moving base pulls the hand to (orientation kept), from the next step on."""
        if self._base_constraint is None:
            raise RuntimeError("move_base: this hand has a fixed base")
        pb.changeConstraint(
            self._base_constraint, [float(x) for x in p_world_base], jointChildFrameOrientation=self._q_world_base,
            maxForce=self.params.base_max_force, physicsClientId=self.client,
        )  # fmt: skip

    def _link_index(self, name: str) -> int:
        if name not in self._link_index_of:
            raise ConfigError(f"link: {name!r} is not in the hand; links: {sorted(self._link_index_of)}")
        return self._link_index_of[name]

    def link_position(self, name: str, p_link: np.ndarray | None = None) -> np.ndarray:
        """(3,) world position of a link's frame, or of the point ``p_link`` (3,) fixed in that frame."""
        i = self._link_index(name)
        if i == -1:
            p, q = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        else:
            state = pb.getLinkState(self.body, i, computeForwardKinematics=True, physicsClientId=self.client)
            p, q = state[4], state[5]
        if p_link is None:
            return np.array(p)
        return np.array(p) + np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3) @ np.asarray(p_link, dtype=float)

    def pad(self, name: str) -> tuple[np.ndarray, float]:
        """A fingertip's sphere: (centre (3,) in its link frame, radius), from the link's collision shape: its
        sphere, or the rounded end of its mesh (``_mesh_pad``)."""
        i = self._link_index(name)
        shapes = pb.getCollisionShapeData(self.body, i, physicsClientId=self.client)
        for shape in shapes:
            if shape[2] == pb.GEOM_SPHERE:
                return np.array(shape[5]), float(shape[3][0])
        if any(shape[2] == pb.GEOM_MESH for shape in shapes):
            p_link_vertices = np.array(pb.getMeshData(self.body, i, physicsClientId=self.client)[1])
            if len(p_link_vertices):
                return _mesh_pad(p_link_vertices)
        raise ConfigError(f"link {name!r}: no sphere (or mesh) collision shape (a fingertip pad) to grasp with")

    def _with_followers(self, q: np.ndarray) -> tuple[list[int], np.ndarray]:
        """q (N,) → (every driven joint's PyBullet index, its value): the listed joints, then the mimic joints."""
        q = np.asarray(q, dtype=np.float64)
        if len(q) != len(self.joint_index):
            raise ValueError(f"expected {len(self.joint_index)} joint values, got {len(q)}")
        followers = self._follower_mult * q[self._follower_col] + self._follower_offset
        return self.joint_index + self._follower_index, np.concatenate([q, followers])

    def reset(self, q: np.ndarray) -> None:
        """Put the joints at q (N,) instantly, at rest (no dynamics); mimic joints where they follow q."""
        for j, value in zip(*self._with_followers(q), strict=True):
            pb.resetJointState(self.body, j, float(value), 0.0, physicsClientId=self.client)

    def drive(self, q_cmd: np.ndarray, steps: int) -> np.ndarray:
        """Position-control toward q_cmd (N,) for ``steps`` physics steps (mimic joints toward where they follow
        it, as a coupled drive would); returns the listed joints reached (N,)."""
        p = self.params
        index, target = self._with_followers(q_cmd)
        pb.setJointMotorControlArray(
            self.body,
            index,
            pb.POSITION_CONTROL,
            targetPositions=[float(x) for x in target],
            positionGains=[p.position_gain] * len(index),
            velocityGains=[p.velocity_gain] * len(index),
            forces=[p.max_force] * len(index),
            physicsClientId=self.client,
        )
        for _ in range(steps):
            pb.stepSimulation(physicsClientId=self.client)
        return self.joint_positions()

    def joint_positions(self) -> np.ndarray:
        states = pb.getJointStates(self.body, self.joint_index, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def self_collisions(self) -> list[Collision]:
        """Link pairs at the current joint state that penetrate (or come within the margin), deepest first."""
        margin = self.params.collision_margin
        found = []
        for a, b in self.pairs:
            points = pb.getClosestPoints(
                self.body, self.body, margin, linkIndexA=a, linkIndexB=b, physicsClientId=self.client
            )
            if points:
                distance = min(pt[8] for pt in points)
                if distance < margin or distance < 0:
                    found.append(Collision(self.link_names[a], self.link_names[b], -distance))
        return sorted(found, key=lambda c: -c.depth)

    @property
    def client(self) -> int:
        """The PyBullet client id, while the hand is open."""
        if self._client is None:
            raise RuntimeError("SimHand: used after close()")
        return self._client

    def close(self) -> None:
        if self._client is not None and pb.isConnected(self._client):
            pb.disconnect(self._client)
        self._client = None

    def __enter__(self) -> SimHand:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
