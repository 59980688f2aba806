"""The Cartesian mapper (``mapper: cartesian``): the robot's fingertips follow the human fingertip poses through
the auxiliary frame {B3}, the middle finger's base (``handretarget.human.tip_poses``).

    ^RW T_REE_i = T'_i · ^B3 T_EE_i · (^REE T_EE_i)⁻¹

^B3 T_EE_i is the human fingertip pose in {B3}; T'_i = [s·R' | t_i] carries {B3} into the robot wrist frame {RW}:
R' = R_robot_human · R_wrist_aux (the human wrist frame's axes in the robot's, as in the vector configs, and
{B3}'s in the human wrist frame), the hand-size scale s and the offset t_i, both from a calibration pose
(``calibration``): the operator holds a known pose (default the flat hand), the robot stands at ``q_cal``, and
T'_i is what maps the one onto the other — s = the robot middle finger's base→tip distance over the human's,
t_i so that the calibration pose's fingertips land on the robot's (``compensation: finger``, each finger its
own t_i) or the middle finger's does and the others keep their places relative to it (``hand``: one t for
all, so a human thumb touching a finger gives robot fingertips touching). ^REE T_EE_i (``tip_rpy``) is the
human fingertip frame's axes in the robot tip link's frame; the tip link's origin is taken as the fingertip.

The robot then solves for those targets with the project's Levenberg–Marquardt (``Backend.solve_targets``):
each fingertip's position exactly (one row wrist→tip), and its orientation by a weighted angle term on two
of its axes (the distal and the nail direction): four joints per finger cannot follow a full pose, so the
orientation weight says how much position it may trade for it. Streaming warm-starts from the previous
answer and pulls toward it (``smoothness``), as the vector mapper does.
"""

from __future__ import annotations

from dataclasses import replace
from typing import ClassVar, Literal

import numpy as np
import torch
from pydantic import BaseModel, ConfigDict, Field, model_validator

from handretarget.config import MapperConfig
from handretarget.errors import ConfigError, InvalidInput
from handretarget.human.hand_model import FINGERS, N_JOINTS, HandShape, HumanHandModel
from handretarget.human.state import HandState
from handretarget.human.tip_poses import R_wrist_aux, pose, tip_poses
from handretarget.objective.cost import VectorObjective
from handretarget.objective.params import ObjectiveParams
from handretarget.objective.targets import Targets, VectorSet
from handretarget.result import BatchResult, RetargetResult
from handretarget.retarget.base import MapperBase
from handretarget.robot.urdf import load_kinematic_model, rpy_xyz_matrix
from handretarget.solver.backend import BackendName, make_backend
from handretarget.solver.params import SolverParams

AXIS_M = 0.02  # length of the robot rows that carry a fingertip axis (any length gives the same direction)
MIN_MIDDLE_M, MAX_MIDDLE_M = 0.03, 0.2  # a calibration pose's middle fingertip from its base: any adult hand


class CartesianFinger(BaseModel):
    """One robot fingertip following one human fingertip."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    human: Literal["thumb", "index", "middle", "ring", "little"]
    tip: str = Field(description="The robot's fingertip link; its origin is the fingertip point.")
    tip_rpy: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0), description="^REE R_EE, roll-pitch-yaw (rad): the human fingertip frame (x along the "
        "distal phalanx, y its flexion axis, z the nail side) in the robot tip link's frame.",
    )


class CartesianObjective(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    position_weight: float = Field(1.0, gt=0, description="Weight of each fingertip's squared position error (m²).")
    orientation_weight: float = Field(
        1e-4, ge=0, description="λ (m²/rad) on each of a fingertip's two axis angles: at 1e-4, 0.1 rad of one axis "
        "costs as much as 3 mm of position. 0: positions only.",
    )
    gamma: float = Field(1e-6, ge=0, description="Pull (m²/rad²) toward q_rest (hybrid: the joint-mapped q).")
    smoothness: float = Field(
        1e-3, ge=0, description="Streaming pull (m²/rad²) toward the previous answer: 0.1 rad between frames costs "
        "as much as 3 mm of fingertip error (docs/benchmarks.md#cartesian-and-hybrid-mappers).",
    )
    angle_smoothing: float = Field(0.01, ge=0, description="δ (rad) of the smoothed angle, as in the vector objective.")


class CalibrationPose(BaseModel):
    """The pose T'_i is calibrated at: the operator's and the robot's."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    human: tuple[float, ...] | None = Field(
        None, description="The parametric hand's 20 joint angles (rad); default all 0, the flat hand. A measured "
        "frame of the operator holding it replaces the model's (CartesianMapper.calibrated).",
    )
    robot: tuple[float, ...] | None = Field(None, description="q_cal (rad, joint_names order); default all 0.")
    compensation: Literal["hand", "finger"] = Field(
        "hand", description="hand: one offset t (the middle finger's) for every finger, so contacts between "
        "fingers survive; finger: each finger its own t_i, so each lands exactly at the calibration pose.",
    )
    scale: float | None = Field(None, gt=0, description="s; default: robot middle base→tip over the human's.")


class CartesianConfig(MapperConfig):
    """A ``mapper: cartesian`` robot config (``models/allegro_right_cartesian.yaml``)."""

    mapper: Literal["cartesian"]
    wrist_link: str
    aux_link: str = Field(description="The robot link at the middle finger's base: where the scale is measured.")
    R_robot_human_rpy: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0), description="Roll-pitch-yaw (rad) taking human wrist-frame vectors into the robot's."
    )
    fingers: tuple[CartesianFinger, ...]
    calibration: CalibrationPose = CalibrationPose()
    q_rest: tuple[float, ...] | None = Field(None, description="Start and regularisation centre; default zeros.")
    ik_ranges: dict[str, tuple[float, float]] = Field(
        default_factory=dict, description="rad, joint → [low, high] within the URDF's: where the IK may go. A "
        "fingertip target nearer than the straight finger reaches is met by bending forward or by a zig-zag "
        "through hyperextension; [0, upper] on the flexion joints keeps the first.",
    )
    objective: CartesianObjective = CartesianObjective()
    solver: SolverParams = SolverParams()

    @model_validator(mode="before")
    @classmethod
    def _old_limits(cls, raw):
        """``limits: {joint: [lo, hi]}`` was this field's name before ``limits`` became the command limits."""
        old = raw.get("limits") if isinstance(raw, dict) else None
        if isinstance(old, dict) and any(isinstance(v, (list, tuple)) for v in old.values()):
            raise ValueError("limits: {joint: [low, high]} (where the IK may go) is now called ik_ranges; "
                             "limits: holds the command's velocity and acceleration limits")
        return raw

    @model_validator(mode="after")
    def _shapes(self) -> CartesianConfig:
        humans = [f.human for f in self.fingers]
        if not humans or "middle" not in humans or len(set(humans)) != len(humans):
            raise ValueError(f"fingers: each human finger at most once, the middle among them; got {humans}")
        for joint, (lo, hi) in self.ik_ranges.items():
            if joint not in self.joint_names or not (np.isfinite([lo, hi]).all() and lo < hi):
                raise ValueError(f"ik_ranges.{joint}: [low, high] with low < high, for one of {list(self.joint_names)}")
        for name, q, n in (("q_rest", self.q_rest, len(self.joint_names)),
                           ("calibration.robot", self.calibration.robot, len(self.joint_names)),
                           ("calibration.human", self.calibration.human, N_JOINTS)):  # fmt: skip
            if q is not None and (len(q) != n or not np.isfinite(q).all()):
                raise ValueError(f"{name}: {n} finite joint angles, got {len(q)}")
        return self


class CartesianMapper(MapperBase):
    """Human fingertip poses in {B3} → robot joint angles by IK to the mapped fingertip poses."""

    KIND: ClassVar[str] = "cartesian"
    Config: ClassVar[type[MapperConfig]] = CartesianConfig
    config: CartesianConfig
    needs = frozenset({"fingertip_poses"})
    START_AT_CENTRE: ClassVar[bool] = False  # a streamed frame starts at q_c instead of the previous answer

    def __init__(self, config: CartesianConfig, backend: BackendName = "compiled", T_aux_tips_cal=None):
        """``T_aux_tips_cal`` (5, 4, 4): the operator's fingertips in the calibration pose (see ``calibrated``);
        default: the parametric hand's at ``calibration.human``."""
        self.fingers = config.fingers
        F = len(self.fingers)
        self._digits = np.array([FINGERS.index(f.human) for f in self.fingers])
        R_tip = [rpy_xyz_matrix(f.tip_rpy, (0.0, 0.0, 0.0))[:3, :3].numpy() for f in self.fingers]
        self._R_ee_ree = np.stack([R.T for R in R_tip])  # (F, 3, 3) (^REE R_EE)⁻¹
        # robot points: the wrist, each tip, and two points along each tip's x (distal) and z (nail) axes
        axes = [(f.tip, *(f"{f.tip}@{','.join(f'{AXIS_M * c:.9g}' for c in R[:, k])}" for k in (0, 2)))
                for f, R in zip(self.fingers, R_tip, strict=True)]  # fmt: skip
        points = [config.wrist_link, config.aux_link, *(p for a in axes for p in a)]
        model = load_kinematic_model(config.urdf, config.joint_names, config.wrist_link, points, config.held)
        lower, upper = model.lower.numpy().copy(), model.upper.numpy().copy()
        for joint, (lo, hi) in config.ik_ranges.items():
            i = config.joint_names.index(joint)
            if lo < lower[i] - 1e-12 or hi > upper[i] + 1e-12:
                raise ConfigError(f"{config.name}: ik_ranges.{joint}: [{lo}, {hi}] must lie within the URDF's "
                                  f"[{lower[i]:.4g}, {upper[i]:.4g}]")  # fmt: skip
            lower[i], upper[i] = lo, hi
        model = replace(model, lower=torch.tensor(lower), upper=torch.tensor(upper))
        rows = [(0, 2 + 3 * k) for k in range(F)] + [(2 + 3 * k, 3 + 3 * k + j) for j in (0, 1) for k in range(F)]
        D = torch.zeros(len(rows), len(points), dtype=torch.float64)
        for v, (tail, head) in enumerate(rows):
            D[v, head], D[v, tail] = 1.0, -1.0
        self.objective_params = ObjectiveParams(
            gamma=config.objective.gamma, smoothness=config.objective.smoothness,
            angle_smoothing=config.objective.angle_smoothing,
        )  # fmt: skip
        objective = VectorObjective(model, VectorSet.plain_rows(D), self.objective_params)
        self.backend = make_backend(backend, objective, config.solver)
        moving = model.ancestor.numpy() > 0  # (P, S): the slots whose joints move each point
        slot_q = model.slot_q.numpy()
        self.tip_joints = tuple(np.unique(slot_q[moving[2 + 3 * k]]) for k in range(F))  # qpos columns, each tip
        rest = np.zeros(len(lower)) if config.q_rest is None else np.asarray(config.q_rest, dtype=np.float64)
        self.q_rest = np.clip(rest, lower, upper)
        self.R_robot_aux = (
            rpy_xyz_matrix(config.R_robot_human_rpy, (0.0, 0.0, 0.0))[:3, :3].numpy() @ R_wrist_aux(config.hand)
        )
        super().__init__(config, lower, upper)
        self._backend_name = backend
        if T_aux_tips_cal is None:
            model_hand = HumanHandModel(HandShape(side=config.hand))
            q_h = np.zeros(N_JOINTS) if config.calibration.human is None else np.asarray(config.calibration.human)
            T_aux_tips_cal = tip_poses(model_hand.keypoints(q_h)[None], q_h[None], config.hand)[0]
        T_aux_tips_cal = np.asarray(T_aux_tips_cal, dtype=np.float64)
        if T_aux_tips_cal.shape != (5, 4, 4) or not np.isfinite(T_aux_tips_cal).all():
            raise InvalidInput(f"calibration: five finite fingertip poses (5, 4, 4), got {T_aux_tips_cal.shape}")
        self.scale, self.t = self._compensation(T_aux_tips_cal)

    # -- the auxiliary-frame chain ------------------------------------------------------------------------
    def _compensation(self, T_aux_tips_cal: np.ndarray) -> tuple[float, np.ndarray]:
        """(s, t (F, 3)) of T'_i from the calibration pose's human fingertips (5, 4, 4) in {B3}."""
        c = self.config.calibration
        q_cal = np.clip(np.zeros(len(self.lower)) if c.robot is None else np.asarray(c.robot), self.lower, self.upper)
        p = self.backend.points(q_cal[None])[0]
        p_robot_tips = p[2::3][: len(self.fingers)]  # (F, 3) in {RW}
        p_human_tips = T_aux_tips_cal[self._digits, :3, 3]  # (F, 3) in {B3}
        middle = [f.human for f in self.fingers].index("middle")
        human_length = float(np.linalg.norm(p_human_tips[middle]))
        if not MIN_MIDDLE_M <= human_length <= MAX_MIDDLE_M:
            raise InvalidInput(
                f"calibration: the middle fingertip lies {human_length * 1e3:.1f} mm from its base; a hand's is "
                f"{MIN_MIDDLE_M * 1e3:.0f}–{MAX_MIDDLE_M * 1e3:.0f} mm (not a calibration pose, or not metres)"
            )
        s = c.scale or float(np.linalg.norm(p_robot_tips[middle] - p[1])) / human_length
        t = p_robot_tips - s * p_human_tips @ self.R_robot_aux.T
        if c.compensation == "hand":
            t = np.broadcast_to(t[middle], t.shape).copy()
        return s, t

    def T_prime(self) -> np.ndarray:
        """(F, 4, 4) T'_i = [s·R' | t_i]: {B3} → {RW}, scaled."""
        return pose(np.broadcast_to(self.scale * self.R_robot_aux, (len(self.fingers), 3, 3)), self.t)

    def fingertip_targets(self, T_aux_tips: np.ndarray) -> np.ndarray:
        """Human fingertips (T, 5, 4, 4) in {B3} → the robot fingertip poses ^RW T_REE (T, F, 4, 4), the
        chain T'_i · ^B3 T_EE_i · (^REE T_EE_i)⁻¹ with its rotation divided by s (T'_i scales positions only)."""
        T_ee_ree = pose(self._R_ee_ree, np.zeros((len(self.fingers), 3)))
        T = self.T_prime() @ T_aux_tips[:, self._digits] @ T_ee_ree
        T[..., :3, :3] /= self.scale
        return T

    def calibrated(self, state: HandState) -> CartesianMapper:
        """This mapper with T'_i from ``state``: one frame of the operator holding the calibration pose
        (``calibration.human``, default the flat hand), so the scale and offsets fit this operator's hand."""
        state = self.read(state, needs={"fingertip_poses"})
        if len(state) != 1:
            raise InvalidInput(f"calibration: one frame of the calibration pose, got {len(state)}")
        return type(self)(self.config, self._backend_name, T_aux_tips_cal=state.array("fingertip_poses")[0])

    # -- solving ------------------------------------------------------------------------------------------
    def _targets(self, R_ee: np.ndarray, P_des: np.ndarray, q_ref: np.ndarray) -> Targets:
        """The human fingertip frame's axes as the robot tips should hold them (T, F, 3, 3), the tip positions
        (T, F, 3), q_ref (T, N) → the rows' targets: the positions exactly (wrist→tip rows), the x (distal) and
        z (nail) axes as directions (angle-only rows, whose robot points lie along those axes)."""
        T, F = P_des.shape[:2]
        zeros = np.zeros((T, F, 3))
        p = self.config.objective
        return Targets(
            target=np.concatenate([P_des, zeros, zeros], 1),
            weight=np.concatenate([np.full((T, F), p.position_weight), np.zeros((T, 2 * F))], 1),
            angle_weight=np.concatenate([np.zeros((T, F)), np.full((T, 2 * F), p.orientation_weight)], 1),
            direction=np.concatenate([zeros, R_ee[..., 0], R_ee[..., 2]], 1),
            q_ref=q_ref,
            human_distance=np.zeros((T, 3 * F)),
            s1_active=np.zeros((T, 3 * F), dtype=bool),
            s2_active=np.zeros((T, 3 * F), dtype=bool),
        )

    def goal(self, state: HandState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What the IK aims for on T frames: (R_ee (T, F, 3, 3): the human fingertip frame's axes in {RW} as the
        robot tips should hold them, i.e. R_des·^REE R_EE; P_des (T, F, 3); q_centre (T, N))."""
        T = self.fingertip_targets(state.array("fingertip_poses"))
        R_ee = T[..., :3, :3] @ self._R_ee_ree.transpose(0, 2, 1)
        return R_ee, T[..., :3, 3], np.broadcast_to(self.q_rest, (len(T), len(self.q_rest)))

    def step(self, state: HandState, previous: np.ndarray | None) -> tuple[RetargetResult, np.ndarray]:
        """Warm-started from the previous answer (or from q_c, ``START_AT_CENTRE``) and pulled toward it:
        γ‖q − q_c‖² + s‖q − q_prev‖² is carried as γ'‖q − q_ref‖² with γ' = γ + s, q_ref = (γ·q_c + s·q_prev)/γ'."""
        R_ee, P_des, q_c = self.goal(state)
        p = self.config.objective
        if previous is None:
            q0, q_ref, gamma = q_c, q_c, p.gamma
        else:
            gamma = p.gamma + p.smoothness
            q0 = q_c if self.START_AT_CENTRE else previous
            q_ref = (p.gamma * q_c + p.smoothness * previous) / gamma if gamma > 0 else q_c
        sol = self.backend.solve_targets(self._targets(R_ee, P_des, q_ref), q0, self.config.solver.max_iters_stream,
                                         gamma=gamma)  # fmt: skip
        return sol.frame(0), sol.qpos

    def solve_batch(self, state: HandState, **options) -> BatchResult:
        """Independent frames, each started at its centre (q_rest; the hybrid's joint-mapped q)."""
        self.refuse_solver_options(options)
        R_ee, P_des, q_c = self.goal(state)
        sol = self.backend.solve_targets(self._targets(R_ee, P_des, q_c), q_c, self.config.solver.max_iters)
        return sol

    def robot_fingertips(self, q: np.ndarray) -> np.ndarray:
        """q (T, N) → the robot fingertip poses (T, F, 4, 4) in {RW}, axes as the human fingertip frame's
        (``tip_rpy`` applied): what the mapping makes of a posture."""
        F = len(self.fingers)
        p = self.backend.points(q)
        tips = p[:, 2::3][:, :F]
        x, z = (p[:, 3::3][:, :F] - tips) / AXIS_M, (p[:, 4::3][:, :F] - tips) / AXIS_M
        y = np.stack([z[..., 1] * x[..., 2] - z[..., 2] * x[..., 1], z[..., 2] * x[..., 0] - z[..., 0] * x[..., 2],
                      z[..., 0] * x[..., 1] - z[..., 1] * x[..., 0]], -1)  # z × x, without np.cross's overhead
        return pose(np.stack([x, y, z], -1), tips)
