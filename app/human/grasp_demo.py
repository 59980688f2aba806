"""Grasp demonstrations: a parametric human hand reaches, closes around an object of a given width and lifts.

One generator for every object: the object's width is its only input about the object. The operator mimes
the grasp at the robot's scale (as a teleoperator watching the robot does): the hand closes until the gap
between the thumb tip and the working fingertips equals ``width · hand_length / robot_hand_length`` less a
fixed squeeze, so that the robot's fingers press into the object rather than stop at its surface.

Grasp types (the fingers that close; the others stay open):
- ``power``: all five (four-finger tasks on a four-finger robot);
- ``tripod``: thumb, index, middle (three-finger tasks);
- ``pinch``: thumb and index tips meet (two-finger tasks).

Phases (seconds at ``fps``): reach down 8 cm, close, settle, lift 12 cm, hold. The wrist moves along world z
with the palm facing down and the fingers along world +x; keypoints are world-frame with Gaussian noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.errors import InvalidInput
from app.human.hand_model import TIP_KEYPOINTS, HandShape, HumanHandModel, pinch_pose

GRASPS = ("power", "tripod", "pinch")
_DEG = np.pi / 180.0
_WORKING = {"power": (1, 2, 3, 4), "tripod": (1, 2), "pinch": (1,)}  # digits besides the thumb (0)
# Closed synergies (deg per digit: abd, then three flexions); open = all zero but a thumb abducted 15 deg.
_CLOSED = {
    "power": [[50, 30, 30, 30], *[[0, 70, 90, 0]] * 4],
    "tripod": [[45, 30, 25, 25], [0, 55, 60, 0], [0, 55, 60, 0], [0, 0, 0, 0], [0, 0, 0, 0]],
}
PHASES_S = {"reach": 1.0, "close": 0.8, "settle": 0.3, "lift": 1.0, "hold": 2.5}
REACH_M, LIFT_M = 0.08, 0.12
SQUEEZE_M = 0.02
# Palm down, fingers along +x: columns are the wrist axes (x palm normal, y, z toward the fingers) in the world.
R_WORLD_WRIST = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])


@dataclass(frozen=True)
class GraspDemo:
    keypoints: np.ndarray  # (T, 21, 3) metres, world frame, with noise
    p_world_wrist: np.ndarray  # (T, 3) the wrist's true path (the keypoint 0 without noise)
    closure: np.ndarray  # (T,) 0 open … 1 the synergy's end; the grasp holds at ``closure_final``
    closure_final: float
    fps: float
    phase_starts: dict[str, int]  # frame where each phase begins


def open_pose() -> np.ndarray:
    """(20,) the synergies' start: a flat hand, thumb abducted 15 deg."""
    q = np.zeros(20)
    q[0] = 15.0 * _DEG
    return q


def closed_pose(grasp: str, model: HumanHandModel) -> np.ndarray:
    """(20,) the synergy's end pose: a full power grasp, a tripod, or thumb tip on index tip."""
    if grasp == "pinch":
        return pinch_pose(model.shape.dip_coupling)
    return model.couple(np.array(_CLOSED[grasp], dtype=float).ravel() * _DEG)


def aperture(grasp: str, model: HumanHandModel, closure: np.ndarray) -> np.ndarray:
    """(K,) closure → (K,) m: the size of what the hand holds at that closure. Tripod and pinch: thumb tip to
    the mean of the working fingertips. Power (the thumb does not meet the fingertips in a fist): the mean
    fingertip's distance to the palm's centre (the mean of the wrist and the four MCPs)."""
    q = open_pose() + np.asarray(closure)[:, None] * (closed_pose(grasp, model) - open_pose())
    p_wrist_kp = model.keypoints(q)  # (K, 21, 3)
    tips = p_wrist_kp[:, list(TIP_KEYPOINTS)]  # (K, 5, 3)
    working = tips[:, list(_WORKING[grasp])].mean(1)
    other = p_wrist_kp[:, [0, 5, 9, 13, 17]].mean(1) if grasp == "power" else tips[:, 0]
    return np.linalg.norm(working - other, axis=-1)


def closure_for(grasp: str, model: HumanHandModel, gap: float) -> float:
    """The least closure whose aperture is ≤ gap (1.0 when even the full synergy stays wider)."""
    c = np.linspace(0.0, 1.0, 201)
    a = aperture(grasp, model, c)
    reached = np.nonzero(a <= gap)[0]
    return float(c[reached[0]]) if reached.size else 1.0


def grasp_demonstration(
    grasp: str,
    width: float,
    *,
    p_world_wrist_grasp: np.ndarray,
    robot_hand_length: float,
    hand_length: float = 0.18,
    noise: float = 0.002,
    rng: np.random.Generator | None = None,
    fps: float = 30.0,
) -> GraspDemo:
    """A reach-close-lift-hold sequence for an object ``width`` m across, the wrist at ``p_world_wrist_grasp``
    (3,) when the hand closes."""
    if grasp not in GRASPS:
        raise InvalidInput(f"grasp: unknown {grasp!r}; valid: {', '.join(GRASPS)}")
    if not (np.isfinite(width) and width >= 0):
        raise InvalidInput(f"width: must be a finite number of metres >= 0, got {width!r}")
    rng = rng or np.random.default_rng(0)
    model = HumanHandModel(HandShape(hand_length=hand_length))
    gap = max(0.0, width * hand_length / robot_hand_length - SQUEEZE_M)
    c_final = closure_for(grasp, model, gap)
    n = {k: max(1, round(v * fps)) for k, v in PHASES_S.items()}
    closure = np.concatenate(
        [
            np.zeros(n["reach"]),
            np.linspace(0.0, c_final, n["close"]),
            np.full(n["settle"] + n["lift"] + n["hold"], c_final),
        ]
    )
    ease = 0.5 - 0.5 * np.cos(np.pi * np.linspace(0.0, 1.0, n["reach"]))
    lift = 0.5 - 0.5 * np.cos(np.pi * np.linspace(0.0, 1.0, n["lift"]))
    height = np.concatenate(
        [REACH_M * (1 - ease), np.zeros(n["close"] + n["settle"]), LIFT_M * lift, np.full(n["hold"], LIFT_M)]
    )
    p_world_wrist = np.asarray(p_world_wrist_grasp, dtype=float) + height[:, None] * np.array([0.0, 0.0, 1.0])
    q = open_pose() + closure[:, None] * (closed_pose(grasp, model) - open_pose())
    p_world_kp = model.keypoints(q) @ R_WORLD_WRIST.T + p_world_wrist[:, None, :]
    p_world_kp = p_world_kp + rng.normal(0.0, noise, p_world_kp.shape)
    starts, k = {}, 0
    for name in PHASES_S:
        starts[name] = k
        k += n[name]
    return GraspDemo(p_world_kp, p_world_wrist, closure, c_final, fps, starts)
