"""A simulated exoskeleton and operator, for tests and the reconstruction experiment.

Each operator (one seed) has a hand of random size (hand length U(0.165, 0.195) m) whose phalanges vary
±10 % around the nominal proportions, distal joints that do not follow κ·PIP exactly (κ × U(0.8, 1.2)), and
finger bases misplaced from the nominal mounting (``NOMINAL_T_W_B``) by N(0, 3 mm) per axis and a rotation of
N(0, 3°) about a random axis. The fingers move as ``handretarget.human.exoskeleton.finger`` says — the same model the
reconstruction inverts, which is what a simulation can and cannot show (docs/exoskeleton.md). Measured poses
get N(0, σ) position noise per axis and a rotation of N(0, σ_rot) about a random axis.
"""

from __future__ import annotations

import numpy as np

from handretarget.human.exoskeleton.calibration import TRACKED, Calibration, FingerCalibration
from handretarget.human.exoskeleton.finger import COUPLING, FingerLengths, forward
from handretarget.human.hand_model import FINGERS, SEGMENT_RATIOS, HumanHandModel
from handretarget.human.tip_poses import MODEL_TO_FINGER, R_wrist_aux, pose

NOMINAL_HAND_LENGTH_M = 0.18


def _pose(R: np.ndarray, p_mm) -> np.ndarray:
    return pose(R, np.asarray(p_mm, dtype=np.float64) / 1e3)


# The manually measured mounting of the seed's exoskeleton (mm): index and middle as printed. The printed thumb
# rotation is not one (its first and third rows are equal, [0.5, 0.5, 0.707]), and its nearest reading points
# the straight thumb across the palm (x_B = (0.5, −0.71, −0.5)), which a Cartesian mapping then carries into the
# robot's palm. So the thumb takes the parametric hand's CMC frame relative to its middle MCP (the middle's
# mounting has {W}'s axes): straight, it points forward and toward the index side at 45° in the palm plane; at
# the printed place (docs/exoskeleton.md#the-manual-baseline).
_R_THUMB = R_wrist_aux("right").T @ HumanHandModel().R_wrist_base[0] @ MODEL_TO_FINGER
NOMINAL_T_W_B = {
    "thumb": _pose(_R_THUMB, (0.0, 20.0, -31.0)),
    "index": _pose(np.eye(3), (70.0, 12.0, -17.0)),
    "middle": _pose(np.eye(3), (70.0, -17.0, -17.0)),
}
# Ranges (rad) of the random motions, per joint θ1, θ2, θ3 (θ4 follows θ3 by the operator's own coupling).
RANGES = {
    "thumb": ((-0.3, 0.5), (0.0, 0.8), (0.0, 0.9)),
    "index": ((-0.25, 0.25), (0.0, 1.4), (0.0, 1.6)),
    "middle": ((-0.25, 0.25), (0.0, 1.4), (0.0, 1.6)),
}


def _rotation(axis_angle: np.ndarray) -> np.ndarray:
    """(..., 3) rotation vectors → (..., 3, 3), Rodrigues."""
    angle = np.linalg.norm(axis_angle, axis=-1, keepdims=True)
    k = axis_angle / np.maximum(angle, 1e-15)
    K = np.zeros((*axis_angle.shape[:-1], 3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    K = K - np.swapaxes(K, -1, -2)
    a = angle[..., None]
    return np.eye(3) + np.sin(a) * K + (1.0 - np.cos(a)) * K @ K


def _random_rotation(rng: np.random.Generator, sigma_rad: float, shape=()) -> np.ndarray:
    axis = rng.normal(size=(*shape, 3))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    return _rotation(axis * rng.normal(0.0, sigma_rad, size=(*shape, 1)))


def nominal_calibration() -> Calibration:
    """The manual baseline: the nominal mounting and the nominal hand's phalanges."""
    fingers = {}
    for digit in TRACKED:
        d1, d2, d3 = SEGMENT_RATIOS[FINGERS.index(digit)] * NOMINAL_HAND_LENGTH_M
        lengths = FingerLengths(float(d1), float(d2), float(d3), COUPLING[digit])
        fingers[digit] = FingerCalibration(digit, NOMINAL_T_W_B[digit], lengths, None)
    return Calibration(fingers, "nominal")


class SimulatedOperator:
    """One operator wearing the exoskeleton; every random choice comes from ``seed``."""

    def __init__(self, seed: int, *, base_mm: float = 3.0, base_deg: float = 3.0, coupling_spread: float = 0.2):
        rng = np.random.default_rng(seed)
        self.rng = rng
        hand_length = rng.uniform(0.165, 0.195)
        self.lengths, self.T_W_B = {}, {}
        for digit in TRACKED:
            d1, d2, d3 = SEGMENT_RATIOS[FINGERS.index(digit)] * hand_length * rng.uniform(0.9, 1.1, 3)
            kappa = COUPLING[digit] * rng.uniform(1.0 - coupling_spread, 1.0 + coupling_spread)
            self.lengths[digit] = FingerLengths(float(d1), float(d2), float(d3), kappa=float(kappa))
            T = NOMINAL_T_W_B[digit].copy()
            T[:3, :3] = T[:3, :3] @ _random_rotation(rng, np.radians(base_deg))
            T[:3, 3] += rng.normal(0.0, base_mm / 1e3, 3)
            self.T_W_B[digit] = T

    def tips(self, digit: str, theta: np.ndarray) -> np.ndarray:
        """θ (T, 4) of one finger → its exact fingertip poses ^W T_EE (T, 4, 4)."""
        return self.T_W_B[digit] @ forward(theta, self.lengths[digit])

    def frames(self, motion: dict[str, np.ndarray], noise_m: float = 0.0, noise_deg: float = 0.0) -> np.ndarray:
        """A motion {digit: θ (T, 4)} → the exoskeleton's frames (T, 3, 4, 4), thumb, index, middle; measured
        with noise when it is asked for, exact otherwise."""
        tips = [self.tips(d, motion[d]) for d in TRACKED]
        if noise_m or noise_deg:
            tips = [self.measure(t, noise_m, noise_deg) for t in tips]
        return np.stack(tips, 1)

    def measure(self, T_W_EE: np.ndarray, noise_m: float, noise_deg: float) -> np.ndarray:
        """Exact poses (..., 4, 4) → as the exoskeleton reads them."""
        out = T_W_EE.copy()
        out[..., :3, :3] = _random_rotation(self.rng, np.radians(noise_deg), T_W_EE.shape[:-2]) @ out[..., :3, :3]
        out[..., :3, 3] += self.rng.normal(0.0, noise_m, T_W_EE.shape[:-2] + (3,))
        return out

    def sweep(self, digit: str, span_deg: float, n: int = 100, noise_m: float = 0.0) -> np.ndarray:
        """The calibration motion: the finger straight, flexed about its base from 0 to ``span_deg`` → (n, 3)
        measured tip positions in {W}."""
        theta = np.zeros((n, 4))
        theta[:, 1] = np.radians(np.linspace(0.0, span_deg, n))
        return self.measure(self.tips(digit, theta), noise_m, 0.0)[:, :3, 3]

    def motion(self, frames: int, rate_hz: float = 50.0) -> dict[str, np.ndarray]:
        """Random smooth joint motions {digit: θ (frames, 4)} within ``RANGES``; θ4 = the operator's κ·θ3."""
        t = np.arange(frames) / rate_hz
        out = {}
        for digit in TRACKED:
            theta = np.zeros((frames, 4))
            for j, (lo, hi) in enumerate(RANGES[digit]):
                f, phase = self.rng.uniform(0.2, 0.6), self.rng.uniform(0.0, 2 * np.pi)
                theta[:, j] = lo + (hi - lo) * (0.5 + 0.5 * np.sin(2 * np.pi * f * t + phase))
            theta[:, 3] = self.lengths[digit].kappa * theta[:, 2]
            out[digit] = theta
        return out
