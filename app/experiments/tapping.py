"""The tapping experiment: the Allegro holds a panel and the operator taps, with the robot's thumb, three points
on a line and one off it, through the joint, Cartesian or hybrid mapping.

Kinematic, no physics: the panel is the plane of the four targets, a tap is the moment the operator judges
the robot thumb tip on its target, and nothing is touched. The targets come from the robot's own forward
kinematics (thumb postures inside its range; the line's midpoint by its IK), so every one is reachable.

A trial is one seeded operator (``ExoOperator``) with the index and middle (and the ring, which follows the
middle) held in a grasp posture — whatever the mapping makes of those held fingers — and the thumb servoed by
eye (``FingertipServo``) from a start posture to each target in turn, at 50 Hz. A target ends with a tap once
the error the operator sees has stayed within ``TOLERANCE_M`` for ``TAP_DWELL_S``, or at ``TIME_LIMIT_S``
(they tap where they are). The error recorded is the true one at the tap, which the operator sees late.
Every mapping of a trial gets the same operator: the same hand, calibration, noise and servo traits.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import torch

from handretarget.errors import ConfigError
from handretarget.experiments.exo_operator import RATE_HZ, ExoOperator, damped_least_squares
from handretarget.experiments.mappings import MAPPINGS, load
from handretarget.human.exoskeleton.finger import couple
from handretarget.human.exoskeleton.simulated import NOMINAL_HAND_LENGTH_M
from handretarget.human.hand_model import FINGERS, SEGMENT_RATIOS
from handretarget.retarget.capabilities import Blended
from handretarget.robot.kinematics import KinematicModel, forward_points
from handretarget.robot.urdf import load_kinematic_model

TARGETS = ("line_1", "line_2", "line_3", "off_line")
TOLERANCE_M = 0.003
TIME_LIMIT_S = 5.0  # per target
TAP_DWELL_S = 0.1  # the seen error stays within tolerance this long before a tap: passing through is not one
WRIST, THUMB_TIP = "wrist", "link_15.0_tip"
THUMB = slice(12, 16)  # the Allegro thumb's joints in qpos (joint_12.0 … joint_15.0)
# Robot thumb postures (rad, joints 12–15) whose tips are the line's ends and the point off it: inside the
# thumb's range and inside what the joint mapping gives of the operator's comfortable thumb motion; a 5 cm line.
LINE_ENDS = ((0.85, 0.30, 0.60, 0.35), (1.10, 0.30, 0.85, 0.45))
OFF_LINE = (0.95, 0.55, 0.70, 0.40)
# The operator's postures (θ1, θ2, θ3 rad; θ4 = their κ·θ3): the held fingers' grasp, the thumb's start.
HOLD = (0.0, 0.6, 0.5)
THUMB_START = (0.0, 0.2, 0.2)  # its joint-mapped tip lies ~3 cm from the first target, as the targets apart


@dataclass(frozen=True)
class Robot:
    """The Allegro's thumb tip, the targets, and the mapping an operator believes in: the robot hand's
    anatomical axes (along the middle finger, toward the index, the back of the hand) read as their own in
    {B3}, scaled by the nominal human middle finger's length over the robot's."""

    model: KinematicModel
    p_RW_targets: np.ndarray  # (4, 3) m, TARGETS order
    R_B3_RW: np.ndarray  # (3, 3)
    scale: float

    def thumb_tip(self, q: np.ndarray) -> np.ndarray:
        """qpos (N,) → the thumb tip (3,) m in the robot wrist frame."""
        return _points(self.model, q)[0]


def _points(model: KinematicModel, q: np.ndarray) -> np.ndarray:
    """qpos (N,) → the model's points (P, 3) m in the robot wrist frame."""
    return forward_points(model, torch.as_tensor(q, dtype=torch.float64)[None], jacobian=False)[0][0].numpy()


@cache
def robot() -> Robot:
    config = load("joint").config  # every mapping drives the same URDF
    links = (THUMB_TIP, "link_4.0", "link_7.0_tip", "link_0.0", "link_8.0")  # tip; middle base, tip; index, ring
    model = load_kinematic_model(config.urdf, config.joint_names, WRIST, links, config.held)
    lo, hi = model.lower[THUMB].numpy(), model.upper[THUMB].numpy()

    def thumb(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = torch.zeros(1, model.n_joints, dtype=torch.float64)
        q[0, THUMB] = torch.as_tensor(x)
        p, J, _ = forward_points(model, q)
        return p[0, 0].numpy(), J[0, 0, :, THUMB].numpy()

    ends = [thumb(np.array(x))[0] for x in LINE_ENDS]
    middle = 0.5 * (ends[0] + ends[1])
    p_mid = thumb(damped_least_squares(thumb, np.mean(LINE_ENDS, 0), middle, lo, hi))[0]
    if np.linalg.norm(p_mid - middle) > 1e-4:
        raise ConfigError(f"LINE_ENDS: the line's midpoint is {np.linalg.norm(p_mid - middle):.4f} m out of reach")
    targets = np.stack([ends[0], middle, ends[1], thumb(np.array(OFF_LINE))[0]])

    _, base, tip, index, ring = _points(model, np.zeros(model.n_joints))
    x = (tip - base) / np.linalg.norm(tip - base)
    y = (index - ring) - (index - ring) @ x * x
    y /= np.linalg.norm(y)
    R_RW_anatomical = np.stack([x, y, np.cross(x, y)], 1)
    human_middle = float(SEGMENT_RATIOS[FINGERS.index("middle")].sum()) * NOMINAL_HAND_LENGTH_M
    return Robot(model, targets, R_RW_anatomical.T, human_middle / float(np.linalg.norm(tip - base)))


@dataclass(frozen=True)
class Trajectory:
    """One mapping's frames of one trial, at 50 Hz."""

    mapping: str
    time_s: np.ndarray  # (T,)
    k: np.ndarray  # (T,) the hybrid's blend (1 = joint, 0 = Cartesian); NaN for a mapper without one
    qpos: np.ndarray  # (T, N) rad
    error_m: np.ndarray  # (T,) the robot thumb tip's distance to the current target
    target: np.ndarray  # (T,) int, index into TARGETS
    tap_error_m: np.ndarray  # (4,) at each tap
    tap_time_s: np.ndarray  # (4,) from the target's start to its tap
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray

    @property
    def within(self) -> np.ndarray:
        return self.tap_error_m <= TOLERANCE_M


def trajectory(seed: int, mapping: str, *, time_limit_s: float | None = None) -> Trajectory:
    """One trial (operator ``seed``) of one mapping, frame by frame; ``time_limit_s`` per target (default
    ``TIME_LIMIT_S``)."""
    r, op = robot(), ExoOperator(seed)
    mapper = load(mapping, op)
    session = mapper.new_session()
    held = {d: couple(np.r_[HOLD, 0.0], op.operator.lengths[d]) for d in ("index", "middle")}
    servo = op.servo("thumb", couple(np.r_[THUMB_START, 0.0], op.operator.lengths["thumb"]), r.R_B3_RW, r.scale)
    limit = round((TIME_LIMIT_S if time_limit_s is None else time_limit_s) * RATE_HZ)
    k, q, err, which, tap_err, tap_frames = [], [], [], [], [], []
    dwell = round(TAP_DWELL_S * RATE_HZ)
    for i, p_target in enumerate(r.p_RW_targets):
        servo.new_target()
        settled = 0  # frames the seen error has stayed within tolerance
        for n in range(1, limit + 1):
            state = op.state({"thumb": servo.theta, **held})
            q.append(session.retarget(state).qpos)
            k.append(float(mapper.blend(state)[0]) if isinstance(mapper, Blended) else np.nan)
            e = r.thumb_tip(q[-1]) - p_target
            err.append(float(np.linalg.norm(e)))
            which.append(i)
            servo.step(e)
            seen = servo.seen_error()
            settled = settled + 1 if seen is not None and np.linalg.norm(seen) <= TOLERANCE_M else 0
            if n == limit or settled >= dwell:
                tap_err.append(err[-1])
                tap_frames.append(n)
                break
    return Trajectory(
        mapping, np.arange(len(q)) / RATE_HZ, np.array(k), np.stack(q), np.array(err), np.array(which),
        np.array(tap_err), np.array(tap_frames) / RATE_HZ, tuple(mapper.joint_names), mapper.lower, mapper.upper,
    )  # fmt: skip


@dataclass(frozen=True)
class Row:
    mapping: str
    trials: int
    error_mm: list[float]  # mean tap error per target, TARGETS order
    time_s: float  # mean time per tap
    within: int  # taps within TOLERANCE_M
    taps: int


def run(trials: int, seed: int = 0, mappings: tuple[str, ...] | None = None) -> list[Row]:
    """Per mapping (default all of ``MAPPINGS``), over operators ``seed`` … ``seed + trials − 1``."""
    rows = []
    for mapping in tuple(MAPPINGS) if mappings is None else mappings:
        runs = [trajectory(seed + t, mapping) for t in range(trials)]
        errors = np.stack([x.tap_error_m for x in runs])  # (trials, 4)
        rows.append(
            Row(
                mapping,
                trials,
                [float(v) for v in 1e3 * errors.mean(0)],
                float(np.mean([x.tap_time_s for x in runs])),
                int(sum(x.within.sum() for x in runs)),
                errors.size,
            )
        )
    return rows
