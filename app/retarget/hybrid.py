"""The hybrid joint–Cartesian mapper (``mapper: hybrid``): fingertip targets blended between what the joint
mapping gives and what the Cartesian mapping gives, by how far apart the human thumb and index tips are.

    P_des = k·P_Q + (1 − k)·P_C,   R_des = R_Q

P_Q, R_Q: the robot's fingertips at the joint-mapped posture q_J (``handretarget.retarget.joint``: robot FK at q_J);
P_C: the Cartesian targets (``handretarget.retarget.cartesian``). k from δ = ‖thumb tip − index tip‖ (human, in {B3})
and two radii r_in < r_out, with u = (δ − r_in)/(r_out − r_in) clipped to [0, 1]:

- ``joint_when: apart`` (default; the seed's task: the bottle power-grasped with the fingers apart in joint
  mapping, the cap turned with the fingertips close in Cartesian): k = ½(1 − cos πu), 0 at r_in, 1 at r_out;
- ``joint_when: close`` (the paper's eq. (9) as printed, k = 1 when the fingers are close), made continuous:
  k = ½(1 + cos πu), 1 at r_in, 0 at r_out. (Printed, k = ½(1 − cos(δπ/(r_out − r_in))), which meets
  neither 1 at r_in nor 0 at r_out.)

The IK then solves for (P_des, R_des) with q_J as its regularisation centre and its start on every frame: at k = 1 the
targets are q_J's own fingertips, so the answer is q_J (up to the streaming pull toward the previous frame);
as k moves, the targets move continuously and the warm-started solve follows them without a jump.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from handretarget.config import MapperConfig
from handretarget.errors import ConfigError
from handretarget.human.hand_model import FINGERS
from handretarget.human.state import HandState
from handretarget.retarget.cartesian import CartesianConfig, CartesianMapper
from handretarget.retarget.joint import JointConfig, JointMap, JointMapper

_THUMB, _INDEX = FINGERS.index("thumb"), FINGERS.index("index")


class BlendParams(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    r_in: float = Field(0.03, gt=0, description="m: thumb–index distance at or under which the fingers are close.")
    r_out: float = Field(0.06, gt=0, description="m: at or over which they are apart.")
    joint_when: Literal["apart", "close"] = Field(
        "apart", description="Which end is the joint mapping (k = 1); the other is Cartesian."
    )

    @model_validator(mode="after")
    def _order(self) -> BlendParams:
        if not self.r_in < self.r_out:
            raise ValueError(f"blend: r_in ({self.r_in}) must be less than r_out ({self.r_out})")
        return self


class HybridConfig(CartesianConfig):
    """A ``mapper: hybrid`` config: a Cartesian config, the joint map (as ``mapper: joint``) and the blend."""

    mapper: Literal["hybrid"]  # type: ignore[assignment]  # its own tag, not the Cartesian one it extends
    joints: tuple[JointMap, ...]
    blend: BlendParams = BlendParams()

    def joint_config(self) -> JointConfig:
        shared = {k: getattr(self, k) for k in MapperConfig.model_fields if k != "mapper"}
        return JointConfig(**shared, mapper="joint", joints=self.joints)

    @model_validator(mode="after")
    def _joint_map(self) -> HybridConfig:
        self.joint_config()  # every joint mapped once, as a joint config requires
        return self


class HybridMapper(CartesianMapper):
    KIND: ClassVar[str] = "hybrid"
    Config: ClassVar[type[MapperConfig]] = HybridConfig
    config: HybridConfig
    needs = frozenset({"joint_angles", "fingertip_poses"})
    # q_J solves k = 1 exactly and moves with the operator's joints: from it a frame takes fewer iterations
    # than from the previous answer (13 against 17 on random glove frames), and the smoothness term still
    # pulls toward the previous answer
    START_AT_CENTRE: ClassVar[bool] = True

    def __init__(self, config: HybridConfig, backend="compiled", T_aux_tips_cal=None):
        self.joint = JointMapper(config.joint_config())
        super().__init__(config, backend, T_aux_tips_cal)
        self._check_fingers()

    def _check_fingers(self) -> None:
        """ConfigError unless the joints that move each Cartesian fingertip are mapped from that same human
        finger: otherwise P_Q and P_C would blend two different fingers (a joint map and a Cartesian map of
        different hands or chains, e.g. through ``extends``)."""
        human_of = {j.robot: j.human for j in self.config.joints}
        for finger, moving in zip(self.fingers, self.tip_joints, strict=True):
            humans = sorted({human_of[self.config.joint_names[j]] for j in moving})
            if not all(h.startswith(f"{finger.human}_") for h in humans):
                raise ConfigError(
                    f"{self.config.name}: the joints moving {finger.tip} ({finger.human}) are mapped from {humans}: "
                    "the joint map and the Cartesian fingers must follow the same human fingers"
                )

    def blend(self, state: HandState) -> np.ndarray:
        """k (T,) for the frames of ``state``: 1 follows the joint mapping, 0 the Cartesian one."""
        return self._k(self.read(state).array("fingertip_poses"))

    def _k(self, T_aux_tips: np.ndarray) -> np.ndarray:
        tips = T_aux_tips[:, :, :3, 3]
        return self.k_of(np.linalg.norm(tips[:, _THUMB] - tips[:, _INDEX], axis=-1))

    def k_of(self, delta: np.ndarray) -> np.ndarray:
        """δ (m) → k, the continuous cosine of the module docstring."""
        b = self.config.blend
        u = np.clip((np.asarray(delta, dtype=np.float64) - b.r_in) / (b.r_out - b.r_in), 0.0, 1.0)
        close_is_joint = 0.5 * (1.0 + np.cos(np.pi * u))
        return close_is_joint if b.joint_when == "close" else 1.0 - close_is_joint

    def goal(self, state: HandState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q_joint = self.joint.map(state.array("joint_angles"))
        T_q = self.robot_fingertips(q_joint)  # (T, F, 4, 4), axes of the human fingertip frame: R_des = R_Q
        T_aux_tips = state.array("fingertip_poses")
        P_c = self.fingertip_targets(T_aux_tips)[..., :3, 3]
        k = self._k(T_aux_tips)[:, None, None]
        return T_q[..., :3, :3], k * T_q[..., :3, 3] + (1.0 - k) * P_c, q_joint
