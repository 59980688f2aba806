"""The joint mapper (``mapper: joint``): each human joint's range mapped linearly onto its robot joint's.

q_r = lo_r + (θ − lo_h)·(hi_r − lo_r)/(hi_h − lo_h), clipped to the robot's limits; ``sign: -1`` runs the robot
range the other way (θ = lo_h gives hi_r). The human side is the parametric hand's 20 joint angles
(``handretarget.human.hand_model.JOINT_NAMES``), which the glove and the exoskeleton give, and which a keypoint input
gets by fitting the parametric hand (``handretarget.human.fit_hand``). Closed form, one frame at a time or a whole
batch: no solver options.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from handretarget.config import MapperConfig
from handretarget.errors import ConfigError
from handretarget.human.hand_model import JOINT_NAMES as HUMAN_JOINTS
from handretarget.human.hand_model import HumanHandModel
from handretarget.human.state import HandState
from handretarget.result import BatchResult, RetargetResult
from handretarget.retarget.base import MapperBase
from handretarget.robot.urdf import read_urdf_limits

Range = tuple[float, float]


class JointMap(BaseModel):
    """One robot joint driven by one human joint."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    robot: str
    human: str
    human_range: Range | None = Field(None, description="rad; default: the parametric hand's range of the joint.")
    robot_range: Range | None = Field(None, description="rad; default: the URDF's limits of the joint.")
    sign: Literal[1, -1] = 1

    @field_validator("human")
    @classmethod
    def _known(cls, value: str) -> str:
        if value not in HUMAN_JOINTS:
            raise ValueError(f"human joint {value!r} is not one of {list(HUMAN_JOINTS)}")
        return value

    @model_validator(mode="after")
    def _ranges(self) -> JointMap:
        for name, r in (("human_range", self.human_range), ("robot_range", self.robot_range)):
            if r is not None and not (np.isfinite(r).all() and r[0] < r[1]):
                raise ValueError(f"{self.robot}: {name} must be [low, high] with low < high, got {list(r)}")
        return self


class JointConfig(MapperConfig):
    """A ``mapper: joint`` robot config (``models/allegro_right_joint.yaml``)."""

    mapper: Literal["joint"]
    joints: tuple[JointMap, ...]

    @model_validator(mode="after")
    def _every_joint_once(self) -> JointConfig:
        mapped = [j.robot for j in self.joints]
        missing = [j for j in self.joint_names if j not in mapped]
        unknown = [j for j in mapped if j not in self.joint_names]
        twice = sorted({j for j in mapped if mapped.count(j) > 1})
        if missing or unknown or twice:
            raise ValueError(
                f"joints: every joint of joint_names once (missing {missing}, not in joint_names {unknown}, "
                f"twice {twice})"
            )
        return self


class JointMapper(MapperBase):
    """Human joint angles → robot joint angles, joint by joint."""

    KIND: ClassVar[str] = "joint"
    Config: ClassVar[type[MapperConfig]] = JointConfig
    config: JointConfig
    needs = frozenset({"joint_angles"})

    def __init__(self, config: JointConfig):
        lower, upper = read_urdf_limits(config.urdf, config.joint_names)
        by_robot = {j.robot: j for j in config.joints}
        maps = [by_robot[name] for name in config.joint_names]  # qpos order
        model = HumanHandModel()
        self._human = np.array([HUMAN_JOINTS.index(j.human) for j in maps])
        h = [j.human_range or (model.lower[i], model.upper[i]) for j, i in zip(maps, self._human, strict=True)]
        r = [j.robot_range or (lo, hi) for j, lo, hi in zip(maps, lower, upper, strict=True)]
        self._lo_h, self._hi_h = (np.array(x, dtype=np.float64) for x in zip(*h, strict=True))
        lo_r, hi_r = (np.array(x, dtype=np.float64) for x in zip(*r, strict=True))
        outside = [m.robot for m, a, b, lo, hi in zip(maps, lo_r, hi_r, lower, upper, strict=True) if a < lo or b > hi]
        if outside:
            raise ConfigError(f"{config.name}: joints {outside}: robot_range must lie within the URDF's limits")
        flip = np.array([j.sign for j in maps]) < 0
        self._from, self._to = np.where(flip, hi_r, lo_r), np.where(flip, lo_r, hi_r)  # θ = lo_h → _from
        super().__init__(config, lower, upper)

    def map(self, human_angles: np.ndarray) -> np.ndarray:
        """(T, 20) rad → (T, N) rad, joint_names order, within the limits."""
        share = (human_angles[:, self._human] - self._lo_h) / (self._hi_h - self._lo_h)
        return np.clip(self._from + share * (self._to - self._from), self.lower, self.upper)

    def step(self, state: HandState, previous) -> tuple[RetargetResult, None]:
        return RetargetResult(self.map(state.array("joint_angles"))[0], 0.0, 0, True), None

    def solve_batch(self, state: HandState, **options) -> BatchResult:
        self.refuse_solver_options(options)
        q = self.map(state.array("joint_angles"))
        T = len(q)
        return BatchResult(q, np.zeros(T), np.zeros(T, dtype=np.int64), np.ones(T, dtype=bool))
