"""The five-to-three mapper: a human hand's five fingertips → the three-finger hand's nine joints, closed form.

Thumb → robot finger 1; the mean of index and middle → finger 2; the mean of ring and little → finger 3.
Each group's fingertip is taken relative to its own base (thumb CMC; the mean of the two MCPs), scaled by
k = L_R / L_H (k_x = k_y = k_z: L_R = l2 + l3, the robot finger's flexing links; L_H the group's straight
reach, its bone-chain length measured on the frame's keypoints times the share of it a straight group
reaches — or a fixed ``scale``), turned into the robot finger's D-H base frame, moved out by l1 along its own
abduction direction (the robot's first flexion joint is l1 from its abduction joint; the human MCP holds
both), and handed to the closed-form IK (``handretarget.robot.three_finger.inverse``), which flags what it cannot
reach (a human curl beyond the robot's joint limits, a splay beyond its ±30°).

The turn R_k, one per finger, is fixed at load time from the parametric hand with its fingers straight (the
rest pose's splay, every flexion joint at 0): the group's straight direction (base → tip) goes to the robot
finger's straight direction (its base x) and the group's flexion direction (where its tip moves as the
fingers curl) to the robot's (its base −z). An open human hand therefore opens the robot hand, a fist closes
it, and abduction stays abduction.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field, model_validator

from handretarget.config import MapperConfig
from handretarget.human.hand_model import JOINT_NAMES as HUMAN_JOINT_NAMES
from handretarget.human.hand_model import HumanHandModel
from handretarget.human.state import HandState
from handretarget.result import BatchResult, RetargetResult
from handretarget.retarget.base import MapperBase
from handretarget.robot import three_finger as tf
from handretarget.sim.params import GraspCheckParams

# Human chains (MediaPipe indices), base first: the thumb from its CMC, the fingers from their MCPs.
CHAINS = {
    "thumb": (1, 2, 3, 4),
    "index": (5, 6, 7, 8),
    "middle": (9, 10, 11, 12),
    "ring": (13, 14, 15, 16),
    "little": (17, 18, 19, 20),
}
GROUPS = (("thumb",), ("index", "middle"), ("ring", "little"))  # robot fingers 1, 2, 3
JOINT_NAMES = tuple(f"finger{k}_joint{j}" for k in (1, 2, 3) for j in (1, 2, 3))
_CURL_RAD = 0.5  # flexion given to every flexion joint of the straight hand to find each group's flexion direction


class FiveToThreeConfig(MapperConfig):
    """A ``mapper: five_to_three`` robot config (``models/three_finger.yaml``)."""

    mapper: Literal["five_to_three"]
    hand: Literal["right", "left"] = Field("right", description="The human hand it follows.")
    joint_names: tuple[str, ...] = JOINT_NAMES
    scale: float | None = Field(
        None, gt=0, description="k = L_R / L_H; None measures L_H, each group's bone chain, on every frame."
    )
    grasp: GraspCheckParams = Field(
        GraspCheckParams(), description="Virtual contact forces and the stability thresholds of the teleop scenes."
    )

    @model_validator(mode="after")
    def _check(self) -> FiveToThreeConfig:
        if tuple(self.joint_names) != JOINT_NAMES:
            raise ValueError(f"joint_names: the five-to-three mapper answers in the order {list(JOINT_NAMES)}")
        return self


def _chain_points(p: np.ndarray, group: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """p (T, 21, 3) → the group's mean base (T, 3), mean tip (T, 3) and mean bone-chain length (T,)."""
    idx = np.array([CHAINS[f] for f in group])  # (F, 4)
    pts = p[:, idx]  # (T, F, 4, 3)
    length = np.linalg.norm(np.diff(pts, axis=2), axis=-1).sum(-1).mean(-1)
    return pts[:, :, 0].mean(1), pts[:, :, -1].mean(1), length


def _frame(straight: np.ndarray, flexion: np.ndarray) -> np.ndarray:
    """Columns (straight, flexion ⊥ straight, straight × flexion), unit: a right-handed basis."""
    e = straight / np.linalg.norm(straight)
    f = flexion - (flexion @ e) * e
    f = f / np.linalg.norm(f)
    return np.stack([e, f, np.cross(e, f)], 1)


def _turns() -> tuple[np.ndarray, np.ndarray]:
    """(3, 3, 3) R_base_wrist per robot finger (human wrist-frame offsets → robot finger base frame), and
    (3,) each group's straight reach as a share of its mean bone-chain length (< 1 where two splayed fingers
    are averaged: their mean tip lies nearer their mean base than either tip does)."""
    model = HumanHandModel()
    flexion = np.array([not name.endswith("abd") for name in HUMAN_JOINT_NAMES])
    straight = np.where(flexion, 0.0, model.rest_pose())  # the rest splay, every flexion joint straight
    p_rest = model.keypoints(model.clip(straight))[None]
    p_curled = model.keypoints(model.clip(straight + _CURL_RAD * flexion))[None]
    robot = _frame(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, -1.0]))  # straight x, flexion −z (D-H base)
    turns, reach = [], []
    for group in GROUPS:
        base, tip, length = _chain_points(p_rest, group)
        _, tip_curled, _ = _chain_points(p_curled, group)
        human = _frame((tip - base)[0], (tip_curled - tip)[0])
        turns.append(robot @ human.T)
        reach.append(np.linalg.norm(tip - base) / length[0])
    return np.stack(turns), np.array(reach)


@dataclass(frozen=True)
class FiveToThreeResult:
    """The mapping's inner figures for one or more frames (T leading)."""

    p_base_targets: np.ndarray  # (T, 3, 3) m, each robot finger's target in its D-H base frame
    reachable: np.ndarray  # (T, 3) bool
    error_m: np.ndarray  # (T, 3) |reached − target|


class FiveToThree(MapperBase):
    """Human hand keypoints → three-finger joint angles, in closed form (no optimiser options)."""

    KIND: ClassVar[str] = "five_to_three"
    Config: ClassVar[type[MapperConfig]] = FiveToThreeConfig
    config: FiveToThreeConfig

    def __init__(self, config: FiveToThreeConfig):
        self.R_base_wrist, self._reach = _turns()  # (3, 3, 3), (3,)
        self.robot_length = np.array([d.l2 + d.l3 for d in tf.FINGER_DIMS])  # (3,) L_R: the flexing links
        lower = np.tile(np.asarray(tf.LIMITS.lower), tf.N_FINGERS)  # (9,) rad, joint_names order
        upper = np.tile(np.asarray(tf.LIMITS.upper), tf.N_FINGERS)
        super().__init__(config, lower, upper)

    def _right(self, state: HandState) -> np.ndarray:
        """The state's keypoints (T, 21, 3) as a right hand: a left hand's wrist frame is the right one's
        mirror in y."""
        p = state.array("keypoints")
        return p * np.array([1.0, -1.0, 1.0]) if self.config.hand == "left" else p

    def step(self, state: HandState, previous: np.ndarray | None) -> tuple[RetargetResult, np.ndarray]:
        """The IK branch nearest the previous answer (3, 3)."""
        theta, inner = self.solve(self._right(state), None if previous is None else previous[None])
        cost = float((inner.error_m[0] ** 2).sum())
        return RetargetResult(theta[0].reshape(-1), cost, 0, bool(inner.reachable[0].all())), theta[0]

    def solve_batch(self, state: HandState, **options) -> BatchResult:
        self.refuse_solver_options(options)
        theta, inner = self.solve(self._right(state))
        return BatchResult(
            qpos=theta.reshape(theta.shape[0], -1),
            cost=(inner.error_m**2).sum(-1),
            iterations=np.zeros(theta.shape[0], dtype=np.int64),
            converged=inner.reachable.all(-1),
        )

    def targets(self, p_wrist: np.ndarray) -> np.ndarray:
        """p_wrist (T, 21, 3) → p_base_targets (T, 3, 3): each robot finger's fingertip target, its base frame."""
        out = np.empty((p_wrist.shape[0], tf.N_FINGERS, 3))
        for k, group in enumerate(GROUPS):
            base, tip, length = _chain_points(p_wrist, group)
            L_H = self._reach[k] * length  # the group's straight reach, from the frame's bone lengths
            scale = self.config.scale if self.config.scale is not None else self.robot_length[k] / L_H
            scale = np.broadcast_to(scale, length.shape)
            v = scale[:, None] * ((tip - base) @ self.R_base_wrist[k].T)  # from the first flexion joint
            # the robot's first flexion joint sits l1 out along the finger's abduction direction (its human
            # counterpart, the MCP, is at the base): add it in the target's own abduction direction
            xy = np.linalg.norm(v[:, :2], axis=-1, keepdims=True)
            direction = np.where(xy > 1e-12, v[:, :2] / np.maximum(xy, 1e-12), [1.0, 0.0])
            # the robot's first flexion joint is l1 out along θ1 (±30°), in front of the base: a tip curled
            # behind it (v_x < 0) has its joint on the far side of the abduction axis from the tip
            direction = direction * np.where(v[:, :1] < 0.0, -1.0, 1.0)
            out[:, k] = v
            out[:, k, :2] += tf.FINGER_DIMS[k].l1 * direction
        return out

    def solve(self, p_wrist: np.ndarray, theta_prev: np.ndarray | None = None):
        """p_wrist (T, 21, 3) → (theta (T, 3, 3) rad, FiveToThreeResult)."""
        targets = self.targets(p_wrist)
        ik = [
            tf.inverse(
                targets[:, k], tf.FINGER_DIMS[k], tf.FINGER_LIMITS[k], None if theta_prev is None else theta_prev[:, k]
            )
            for k in range(tf.N_FINGERS)
        ]
        theta = np.stack([r.theta for r in ik], 1)
        inner = FiveToThreeResult(targets, np.stack([r.reachable for r in ik], 1), np.stack([r.error_m for r in ik], 1))
        return theta, inner
