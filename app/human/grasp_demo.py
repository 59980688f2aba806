"""Grasp demonstrations: a parametric human hand reaches down, closes a grasp synergy, lifts and holds.

One generator for every object. How far the hand closes (``closure``, 0 open … 1 the synergy's end) is the
caller's: a teleoperator closes until the *robot* holds the object, so the grasp suite derives it from the
object's width through the robot's own closing geometry (``app/experiments/grasp.py``).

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

from handretarget.errors import InvalidInput
from handretarget.human.hand_model import HandShape, HumanHandModel, pinch_pose

GRASPS = ("power", "tripod", "pinch")
_DEG = np.pi / 180.0
# Closed synergies (deg per digit: abd, then three flexions); open = all zero but a thumb abducted 15 deg.
CLOSED = {
    "power": [[45, 40, 20, 20], *[[0, 60, 70, 0]] * 4],
    "tripod": [[45, 30, 25, 25], [0, 55, 60, 0], [0, 55, 60, 0], [0, 0, 0, 0], [0, 0, 0, 0]],
}
PHASES_S = {"reach": 1.0, "close": 0.8, "settle": 0.3, "lift": 1.0, "hold": 2.5}
REACH_M, LIFT_M = 0.08, 0.12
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
    return model.couple(np.array(CLOSED[grasp], dtype=float).ravel() * _DEG)


def synergy(grasp: str, model: HumanHandModel, closure) -> np.ndarray:
    """(K,) closure → (K, 20) joint angles: open pose + closure · (closed pose − open pose)."""
    c = np.atleast_1d(np.asarray(closure, dtype=float))
    return open_pose() + c[:, None] * (closed_pose(grasp, model) - open_pose())


def grasp_demonstration(
    grasp: str,
    closure: float,
    *,
    p_world_wrist_grasp: np.ndarray,
    hand_length: float = 0.18,
    noise: float = 0.002,
    rng: np.random.Generator | None = None,
    fps: float = 30.0,
    phases_s: dict[str, float] | None = None,
) -> GraspDemo:
    """A reach-close-lift-hold sequence closing to ``closure``, the wrist at ``p_world_wrist_grasp`` (3,) when
    the hand closes. ``phases_s`` replaces ``PHASES_S`` (every phase, seconds)."""
    if grasp not in GRASPS:
        raise InvalidInput(f"grasp: unknown {grasp!r}; valid: {', '.join(GRASPS)}")
    if not (isinstance(closure, (int, float)) and 0.0 <= closure <= 1.0):
        raise InvalidInput(f"closure: must be a number in [0, 1], got {closure!r}")
    rng = rng or np.random.default_rng(0)
    model = HumanHandModel(HandShape(hand_length=hand_length))
    c_final = float(closure)
    phases_s = PHASES_S if phases_s is None else phases_s
    if set(phases_s) != set(PHASES_S) or not all(np.isfinite(v) and v > 0 for v in phases_s.values()):
        raise InvalidInput(f"phases_s: a positive duration (s) for each of {list(PHASES_S)}, got {phases_s!r}")
    n = {k: max(2, round(phases_s[k] * fps)) for k in PHASES_S}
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
    q = synergy(grasp, model, closure)
    p_world_kp = model.keypoints(q) @ R_WORLD_WRIST.T + p_world_wrist[:, None, :]
    p_world_kp = p_world_kp + rng.normal(0.0, noise, p_world_kp.shape)
    starts, k = {}, 0
    for name in PHASES_S:  # in phase order
        starts[name] = k
        k += n[name]
    return GraspDemo(p_world_kp, p_world_wrist, closure, c_final, fps, starts)
