"""A simulated operator wearing the exoskeleton, as the teleoperation experiments (tapping, bottle cap) use it.

One seed gives one operator (``SimulatedOperator``: hand size, phalanges, coupling, misplaced finger bases),
calibrated by the arc fit as a user would be (one 90° sweep per tracked finger), and read through the fused
IK: ``state`` turns the operator's joint angles into what a mapper receives, with the exoskeleton's noise.

The operator acts through ``reach`` (their own finger IK: where they want a fingertip → their joint angles)
and ``servo`` (closing a fingertip error they see on the robot; see ``FingertipServo``). What the model
leaves out: learning (the operator never adapts to the mapping), tremor and fatigue, contact and force,
anticipation beyond the one delayed correction, and any motion of the wrist or of the fingers not asked for.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from handretarget.human.exoskeleton.calibration import TRACKED, calibrate
from handretarget.human.exoskeleton.finger import NoiseModel, couple, forward
from handretarget.human.exoskeleton.reconstruct import Reconstructor
from handretarget.human.exoskeleton.simulated import RANGES, SimulatedOperator, _random_rotation
from handretarget.human.state import HandState

SWEEP_DEG = 90.0  # the calibration arc, as the reconstruction experiment's default
RATE_HZ = 50.0
# Where the operator's own IK may put θ1, θ2, θ3: the random motions' comfortable ranges (``RANGES``) widened
# by 0.15 rad, since a target may ask for more than a comfortable motion; never a PIP (θ3) below 0, which the
# reconstruction cannot read (it clamps hyperextension), and at most 0.1 rad of MCP hyperextension.
WIDEN_RAD = 0.15
LOWEST_RAD = (-np.inf, -0.1, 0.0)  # θ1, θ2, θ3
REACH_RANGES = {
    d: np.array([(max(lo - WIDEN_RAD, floor), hi + WIDEN_RAD) for (lo, hi), floor in zip(r, LOWEST_RAD, strict=True)])
    for d, r in RANGES.items()
}  # (3, 2) rad per digit: θ1, θ2, θ3 × low, high
DLS_ITERATIONS = 30
DLS_TOL_M = 1e-5
DLS_DAMPING_M = 0.005  # λ: about a twentieth of a finger's reach per radian, so a near-singular step stays small
FD_STEP_RAD = 1e-7


def damped_least_squares(fk, x0: np.ndarray, p_target: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Joint angles (n,) within [lo, hi] that put a point at ``p_target`` (3,) m, or as near as the limits let;
    ``fk(x) -> (p (3,), J (3, n))``. Small chains (a finger, a thumb): plain damped least squares, clipped."""
    x = np.clip(x0, lo, hi)
    for _ in range(DLS_ITERATIONS):
        p, J = fk(x)
        r = p_target - p
        if np.linalg.norm(r) < DLS_TOL_M:
            break
        step = np.clip(x + J.T @ np.linalg.solve(J @ J.T + DLS_DAMPING_M**2 * np.eye(3), r), lo, hi) - x
        x = x + step
        if np.abs(step).max() < FD_STEP_RAD:  # held at its limits: as near as it gets
            break
    return x


@dataclass(frozen=True)
class ServoTraits:
    """How one operator corrects an error they see: drawn once per seed, so the same whichever mapping runs."""

    R_misjudged: np.ndarray  # (3, 3) their error in judging directions, applied after the nominal mapping
    scale_misjudged: float  # × the nominal scale (their sense of how far to move per robot millimetre)
    gain_per_s: float  # share of the seen error they correct per second (their pace)
    delay_s: float  # from the robot's motion to their reaction
    max_speed_m_s: float  # their fingertip's top speed

    @classmethod
    def draw(cls, rng: np.random.Generator) -> ServoTraits:
        # 10° of misjudged direction; gain 3/s (a 0.3 s time constant) × pace U(0.8, 1.25); visuomotor delay
        # U(0.15, 0.25) s; 0.3 m/s, a quick human fingertip
        return cls(_random_rotation(rng, np.radians(10.0)), float(rng.uniform(0.8, 1.25)),
                   3.0 * float(rng.uniform(0.8, 1.25)), float(rng.uniform(0.15, 0.25)), 0.3)  # fmt: skip


class ExoOperator:
    """One seeded operator, calibrated, with the exoskeleton's measurement noise (σ per axis, σ of rotation)."""

    def __init__(self, seed: int, *, noise_mm: float = 0.5, noise_deg: float = 0.5):
        self.operator = SimulatedOperator(seed)
        self.noise_m, self.noise_deg = noise_mm / 1e3, noise_deg
        self.calibration = calibrate({d: self.operator.sweep(d, SWEEP_DEG, noise_m=self.noise_m) for d in TRACKED})
        # the fused IK is told the noise; a σ must be positive, so a noise-free operator gets a floor
        noise = NoiseModel(position_m=max(noise_mm, 0.01) / 1e3, rotation_rad=np.radians(max(noise_deg, 0.01)))
        self.reconstructor = Reconstructor(self.calibration, noise=noise)
        # apart from the SimulatedOperator's own stream (hand, then measurement noise), so the number of frames
        # measured never changes the traits
        self.rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))
        self.traits = ServoTraits.draw(self.rng)
        self.T_B3_W = np.linalg.inv(self.operator.T_W_B["middle"])

    def state(self, theta: dict[str, np.ndarray]) -> HandState:
        """θ (4,) rad per tracked digit → one measured, reconstructed frame, as the mapper receives it."""
        motion = {d: np.asarray(theta[d], dtype=np.float64)[None] for d in TRACKED}
        poses = self.operator.frames(motion, self.noise_m, self.noise_deg)[0]
        return self.reconstructor.state(poses)

    def calibration_state(self) -> HandState:
        """The calibration pose (every finger straight, θ = 0), measured: what ``mapper.calibrated`` takes."""
        return self.state({d: np.zeros(4) for d in TRACKED})

    def tip(self, digit: str, theta: np.ndarray) -> np.ndarray:
        """θ (4,) → the exact fingertip position (3,) m in the middle finger's base frame {B3}."""
        return (self.T_B3_W @ self.operator.tips(digit, np.asarray(theta, dtype=np.float64)[None])[0])[:3, 3]

    def reach(self, digit: str, p_B3_target: np.ndarray, theta0: np.ndarray) -> np.ndarray:
        """The operator's own finger IK: θ (4,) putting ``digit``'s tip at ``p_B3_target`` (3,) m, or as near
        as ``REACH_RANGES`` allow; from ``theta0``, θ4 = the operator's κ·θ3."""
        lengths = self.operator.lengths[digit]
        T_B3_B = self.T_B3_W @ self.operator.T_W_B[digit]

        def tip(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            # a forward-difference Jacobian: three columns, one FK call
            X = np.vstack([x, x + FD_STEP_RAD * np.eye(3)])
            p = forward(couple(np.c_[X, X[:, 2:]], lengths), lengths)[:, :3, 3] @ T_B3_B[:3, :3].T + T_B3_B[:3, 3]
            return p[0], (p[1:] - p[0]).T / FD_STEP_RAD

        lo, hi = REACH_RANGES[digit].T
        x = damped_least_squares(tip, np.asarray(theta0, dtype=np.float64)[:3], p_B3_target, lo, hi)
        return couple(np.r_[x, 0.0], lengths)

    def servo(self, digit: str, theta0: np.ndarray, R_B3_RW: np.ndarray, scale: float) -> FingertipServo:
        """A servo of ``digit`` from θ0, with this operator's traits around the nominal perceived mapping:
        ``R_B3_RW`` (3, 3) the robot wrist frame's directions as the operator reads them in their hand,
        ``scale`` their metres per robot metre (the same for every mapping: they do not know which runs)."""
        R = scale * self.traits.scale_misjudged * self.traits.R_misjudged @ np.asarray(R_B3_RW, dtype=np.float64)
        return FingertipServo(self, digit, np.asarray(theta0, dtype=np.float64), R)


class FingertipServo:
    """The operator closing a robot fingertip's error by eye, one frame at a time.

    Each frame the operator sees the error e (robot fingertip − target, robot wrist frame) as it was
    ``delay_s`` ago, and moves their own fingertip by −gain·dt·M·e (M: their perceived mapping, a rotation and
    a scale), at most ``max_speed_m_s``·dt, through their own IK. A proportional correction on a delayed error:
    no prediction of their own motion since, no learning of the real mapping, no tremor.
    """

    def __init__(self, op: ExoOperator, digit: str, theta0: np.ndarray, M_B3_RW: np.ndarray):
        self.op, self.digit, self.theta, self.M = op, digit, theta0.copy(), M_B3_RW
        self._dt = 1.0 / RATE_HZ
        self._seen: deque[np.ndarray] = deque(maxlen=round(op.traits.delay_s * RATE_HZ) + 1)

    def seen_error(self) -> np.ndarray | None:
        """The error (3,) m the operator perceives now (``delay_s`` old); None until the first one reaches them."""
        return self._seen[0] if len(self._seen) == self._seen.maxlen else None

    def step(self, e_RW: np.ndarray) -> np.ndarray:
        """The robot fingertip's error now (3,) m, robot wrist frame → the operator's θ (4,) for the next frame."""
        self._seen.append(np.asarray(e_RW, dtype=np.float64))
        e = self.seen_error()
        if e is None:
            return self.theta
        dp = -self.op.traits.gain_per_s * self._dt * (self.M @ e)
        limit = self.op.traits.max_speed_m_s * self._dt
        dp *= min(1.0, limit / max(float(np.linalg.norm(dp)), 1e-12))
        self.theta = self.op.reach(self.digit, self.op.tip(self.digit, self.theta) + dp, self.theta)
        return self.theta

    def new_target(self, theta0: np.ndarray | None = None) -> None:
        """A new target: the errors seen so far refer to the old one, so forget them (the operator reacts to the
        new target after their delay); optionally restart from θ0."""
        self._seen.clear()
        if theta0 is not None:
            self.theta = np.asarray(theta0, dtype=np.float64).copy()
