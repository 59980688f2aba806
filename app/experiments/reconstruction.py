"""Joint-space reconstruction from exoskeleton fingertip poses: arc-fitting calibration against the manual
baseline (the nominal mounting and a nominal hand), on simulated operators (``SimulatedOperator``).

A trial: one operator (seed), a calibration sweep per tracked finger, then random smooth joint motions measured
by the exoskeleton; the calibrations reconstruct the same measured frames, and the error is reconstructed −
true, per joint, over every frame. The fused IK is told the condition's noise (what a user would set for
their exoskeleton); ``arc_closed_form`` is the seed's closed form alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handretarget.human.exoskeleton.calibration import TRACKED, calibrate
from handretarget.human.exoskeleton.finger import NoiseModel
from handretarget.human.exoskeleton.reconstruct import Reconstructor
from handretarget.human.exoskeleton.simulated import SimulatedOperator, nominal_calibration
from handretarget.human.hand_model import FINGERS, JOINT_NAMES

METHODS = ("arc", "arc_closed_form", "manual")  # calibration, and the IK (fused unless it says closed form)
# the 12 tracked joints, as the parametric hand names them (thumb CMC abd/flex, MCP, IP; finger abd, MCP, PIP, DIP)
JOINTS = tuple(JOINT_NAMES[FINGERS.index(d) * 4 + j] for d in TRACKED for j in range(4))


@dataclass(frozen=True)
class Condition:
    span_deg: float = 90.0  # the calibration sweep's arc
    noise_mm: float = 0.5  # σ of the measured positions, per axis
    noise_deg: float = 0.5  # σ of the measured rotations' angle
    frames: int = 200  # per trial, at 50 Hz


def trial_errors(seed: int, c: Condition) -> dict[str, np.ndarray]:
    """{method: reconstructed − true (frames, 12) rad} for one simulated operator."""
    op = SimulatedOperator(seed)
    arcs = {d: op.sweep(d, c.span_deg, noise_m=c.noise_mm / 1e3) for d in TRACKED}
    motion = op.motion(c.frames)
    poses = op.frames(motion, c.noise_mm / 1e3, c.noise_deg)
    truth = np.concatenate([motion[d] for d in TRACKED], 1)
    columns = [FINGERS.index(d) * 4 + j for d in TRACKED for j in range(4)]
    arc = calibrate(arcs)
    # the fused IK is told the condition's noise; a noise-free condition gets a floor, as a σ must be positive
    noise = NoiseModel(position_m=max(c.noise_mm, 0.01) / 1e3, rotation_rad=np.radians(max(c.noise_deg, 0.01)))
    ways = {
        "arc": Reconstructor(arc, noise=noise),
        "arc_closed_form": Reconstructor(arc, noise=None),
        "manual": Reconstructor(nominal_calibration(), noise=noise),
    }
    return {m: r.joint_angles(poses).joint_angles[:, columns] - truth for m, r in ways.items()}


def run(trials: int, c: Condition = Condition(), seed: int = 0) -> dict[str, np.ndarray]:
    """{method: errors (trials · frames, 12) rad} over seeds ``seed`` … ``seed + trials − 1``."""
    runs = [trial_errors(seed + k, c) for k in range(trials)]
    return {m: np.concatenate([r[m] for r in runs]) for m in METHODS}


def rms_deg(errors: np.ndarray) -> np.ndarray:
    return np.degrees(np.sqrt((errors**2).mean(0)))


def max_deg(errors: np.ndarray) -> np.ndarray:
    return np.degrees(np.abs(errors).max(0))
