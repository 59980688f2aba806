"""One finger of the exoskeleton's model: four revolute joints, forward and inverse kinematics.

Frames and signs (every finger; the thumb's base is its CMC):
- {B} at the base joint (MCP; thumb CMC). x_B: the finger's straight direction at θ = 0; y_B: the flexion
  axis; z_B = x_B × y_B, the dorsal side (away from the palm).
- Joint 1 (abduction) turns about z_B; θ1 > 0 turns the finger toward +y_B. Joints 2, 3, 4 (MCP, PIP, DIP;
  thumb: CMC flexion, MCP, IP) turn about the rotated y axis; θ > 0 is flexion, toward −z_B (the palm).
- {EE} on the fingertip, at the end of the distal phalanx: x_EE along the distal phalanx, y_EE the flexion
  axis, z_EE its dorsal side; at θ = 0 it has {B}'s axes, d1 + d2 + d3 out along x_B.

    ^B T_EE(θ) = Rz(θ1) · Ry(θ2) · Tx(d1) · Ry(θ3) · Tx(d2) · Ry(θ4) · Tx(d3)

so the tip lies in the finger's plane at ρ = d1 c2 + d2 c23 + d3 c234 from the z_B axis and at height
h = −(d1 s2 + d2 s23 + d3 s234), and θ4 = κ·θ3 couples the distal joint (κ per digit, ``COUPLING``).

The inverse reads the seed's closed form: θ1 = atan2(r24, r14); the DIP joint lies d3 back along the measured
x_EE (α = ρ − d3·r33, τ = −r34 + d3·r31); β = atan2(τ, α), and the law of cosines in the MCP–PIP–DIP triangle
gives θ2 = β − γ and θ3 = π − φ. Two cases the printed form does not cover are handled: a fingertip curled
behind its base (ρ < 0 in the finger's plane, where atan2(r24, r14) is off by π) is recognised from the
measured flexion axis y_EE, which gives θ1 without the position (also used when the tip is within
``NEAR_AXIS`` of the finger's length from the abduction axis, where its azimuth is noise); an unreachable
DIP (farther than d1 + d2, or nearer than |d1 − d2|) clamps the cosines and is flagged. Never a NaN for
finite input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from handretarget.errors import InvalidInput

COUPLING = {"thumb": 0.6, "index": 0.32, "middle": 0.36, "ring": 0.16, "little": 0.25}  # κ = θ4 / θ3
NEAR_AXIS = 0.25  # a tip nearer the abduction axis than this share of the finger's length: θ1 from y_EE


@dataclass(frozen=True)
class FingerLengths:
    """Phalanges (m): proximal, middle, distal (thumb: metacarpal, proximal, distal), and the coupling κ."""

    d1: float | np.ndarray
    d2: float | np.ndarray
    d3: float | np.ndarray
    kappa: float | np.ndarray

    def __post_init__(self) -> None:
        lengths = np.array([self.d1, self.d2, self.d3], dtype=np.float64)
        if not (np.isfinite(lengths).all() and (lengths > 0).all() and np.isfinite(self.kappa).all()):
            raise InvalidInput("finger lengths: every phalanx must be a positive finite length, κ finite")

    @property
    def total(self) -> float:
        return self.d1 + self.d2 + self.d3


@dataclass(frozen=True)
class NoiseModel:
    """What the fused IK expects of a measurement: σ of positions (per axis) and of rotations, and how far the
    operator's distal coupling may be from κ (a fraction of κ)."""

    position_m: float = 0.0005
    rotation_rad: float = np.radians(0.5)
    coupling: float = 0.2

    def __post_init__(self) -> None:
        values = (self.position_m, self.rotation_rad, self.coupling)
        if not all(np.isfinite(v) and v > 0 for v in values):
            raise InvalidInput(f"noise: every σ must be positive and finite, got {values}")


@dataclass(frozen=True)
class FingerIK:
    """T frames: θ (T, 4) rad, and per frame whether the DIP was out of reach and by how much."""

    theta: np.ndarray  # (T, 4): abduction, MCP, PIP, DIP (= κ·PIP)
    reachable: np.ndarray  # (T,) bool
    error_m: np.ndarray  # (T,) how far the DIP lies outside the reachable shell (0 when reachable)
    behind: np.ndarray  # (T,) bool: the fingertip was curled behind the base (θ1 taken from the flexion axis)
    consistent: np.ndarray  # (T,) bool: the fused IK's two θ3 estimates agree within 3σ (always, closed form)


def _rz(a: np.ndarray) -> np.ndarray:
    c, s, o, i = np.cos(a), np.sin(a), np.zeros_like(a), np.ones_like(a)
    return np.stack([c, -s, o, s, c, o, o, o, i], -1).reshape(*np.shape(a), 3, 3)


def _ry(a: np.ndarray) -> np.ndarray:
    c, s, o, i = np.cos(a), np.sin(a), np.zeros_like(a), np.ones_like(a)
    return np.stack([c, o, s, o, i, o, -s, o, c], -1).reshape(*np.shape(a), 3, 3)


def forward(theta: np.ndarray, f: FingerLengths) -> np.ndarray:
    """θ (..., 4) rad → ^B T_EE (..., 4, 4). θ4 is used as given (``couple`` makes it κ·θ3)."""
    theta = np.asarray(theta, dtype=np.float64)
    t1, t2, t3, t4 = np.moveaxis(theta, -1, 0)
    a2, a3, a4 = t2, t2 + t3, t2 + t3 + t4
    rho = f.d1 * np.cos(a2) + f.d2 * np.cos(a3) + f.d3 * np.cos(a4)
    h = -(f.d1 * np.sin(a2) + f.d2 * np.sin(a3) + f.d3 * np.sin(a4))
    T = np.zeros((*theta.shape[:-1], 4, 4))
    T[..., :3, :3] = _rz(t1) @ _ry(a4)
    T[..., 0, 3] = rho * np.cos(t1)
    T[..., 1, 3] = rho * np.sin(t1)
    T[..., 2, 3] = h
    T[..., 3, 3] = 1.0
    return T


def couple(theta: np.ndarray, f: FingerLengths) -> np.ndarray:
    """θ (..., 4) with θ4 replaced by κ·θ3."""
    out = np.array(theta, dtype=np.float64)
    out[..., 3] = f.kappa * out[..., 2]
    return out


def inverse(T_B_EE: np.ndarray, f: FingerLengths, noise: NoiseModel | None = None) -> FingerIK:
    """^B T_EE (T, 4, 4), finite → θ (T, 4) with θ4 = κ·θ3; see the module docstring. ``f``'s fields may be
    (T,) arrays, one finger per row (several fingers in one call). With ``noise``, θ2 and θ3 also use the
    distal phalanx's measured orientation (``_fuse``); without, they are the closed form's."""
    T = np.ascontiguousarray(T_B_EE, dtype=np.float64)
    n = T.shape[0]

    def rows(x):
        return np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=np.float64), (n,)))


    fused = noise is not None
    noise = noise or NoiseModel()
    theta, error = np.empty((n, 4)), np.empty(n)
    behind, consistent = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
    _inverse_rows(
        T, rows(f.d1), rows(f.d2), rows(f.d3), rows(f.kappa), fused, noise.position_m, noise.rotation_rad,
        noise.coupling, theta, error, behind, consistent,
    )  # fmt: skip
    return FingerIK(theta=theta, reachable=error <= 1e-9, error_m=error, behind=behind, consistent=consistent)


@nb.njit(cache=True, nogil=True)
def _gamma(t3: float, d1: float, d2: float) -> tuple[float, float]:
    """The MCP→DIP line's angle below the proximal phalanx at PIP flexion θ3, and its derivative in θ3."""
    c = math.cos(t3)
    delta2 = max(d1 * d1 + d2 * d2 + 2.0 * d1 * d2 * c, 1e-24)  # 0 only for d1 = d2 folded flat
    return math.atan2(d2 * math.sin(t3), d1 + d2 * c), d2 * (d2 + d1 * c) / delta2


@nb.njit(cache=True, nogil=True)
def _fuse(t3_cos, beta, psi, delta, d1, d2, d3, kappa, s_pos, s_rot, s_coupling):
    """θ3 from the law of cosines (the DIP's distance: flat where the finger is straight) and from the distal
    phalanx's measured angle (ψ − β = (1 + κ)·θ3 − γ(θ3): steep everywhere, but it trusts θ4 = κ·θ3),
    weighted by the variance each has under the noise model; θ2 = β − γ(θ3)."""
    s_dip2 = s_pos * s_pos + (d3 * s_rot) ** 2  # the DIP's position, per axis
    t3 = t3_cos
    for _ in range(4):  # Newton on g(θ3) = (1 + κ)θ3 − γ(θ3) − (ψ − β); g' ≥ 1 + κ − d2/(d1 − d2) > 0 here
        gamma, d_gamma = _gamma(t3, d1, d2)
        t3 = t3 - ((1.0 + kappa) * t3 - gamma - (psi - beta)) / (1.0 + kappa - d_gamma)
    d_gamma = _gamma(t3, d1, d2)[1]
    slope = 1.0 + kappa - d_gamma
    dd = max(delta, 1e-6)
    var_angle = (s_rot * s_rot + s_dip2 / (dd * dd) + (s_coupling * kappa * t3) ** 2) / (slope * slope)
    d_delta = max(d1 * d2 * abs(math.sin(t3_cos)) / dd, 1e-9)  # ∂δ/∂θ3
    var_cos = s_dip2 / (d_delta * d_delta)
    consistent = (t3 - t3_cos) ** 2 <= 9.0 * (var_angle + var_cos)  # within 3σ: else a DIP off κ·PIP, say
    w = var_angle / (var_angle + var_cos)  # the law of cosines' share
    t3 = min(max(w * t3_cos + (1.0 - w) * t3, 0.0), math.pi)  # the model's range: no hyperextension
    return beta - _gamma(t3, d1, d2)[0], t3, consistent


@nb.njit(cache=True, nogil=True)
def _inverse_rows(T, d1s, d2s, d3s, kappas, fused, s_pos, s_rot, s_coupling, theta, error, behind, consistent):
    for i in range(T.shape[0]):
        r = T[i]
        d1, d2, d3, kappa = d1s[i], d2s[i], d3s[i], kappas[i]
        x, y, z = r[0, 3], r[1, 3], r[2, 3]
        t1 = math.atan2(y, x)
        rho = math.hypot(x, y)
        t1_axis = math.atan2(-r[0, 1], r[1, 1])  # y_EE = Rz(θ1)·ŷ = (−sin θ1, cos θ1, 0)
        back = math.cos(t1 - t1_axis) < 0.0  # the tip lies on the far side of the abduction axis
        if back:
            rho = -rho
        # near the abduction axis the tip's azimuth says little (a millimetre of noise turns it by degrees):
        # the flexion axis gives θ1 there, and wherever the tip is behind the base
        if back or rho < NEAR_AXIS * (d1 + d2 + d3):
            t1 = t1_axis
        alpha = rho - d3 * r[2, 2]
        tau = -z + d3 * r[2, 0]
        delta = math.hypot(tau, alpha)
        beta = math.atan2(tau, alpha)
        far, near = d1 + d2, abs(d1 - d2)
        error[i] = max(delta - far, 0.0) + max(near - delta, 0.0)
        d = min(max(delta, max(near, 1e-12)), far)
        gamma = math.acos(min(max((d1 * d1 + d * d - d2 * d2) / (2.0 * d1 * d), -1.0), 1.0))
        phi = math.acos(min(max((d1 * d1 + d2 * d2 - d * d) / (2.0 * d1 * d2), -1.0), 1.0))
        t2, t3 = beta - gamma, math.pi - phi
        consistent[i] = True
        if fused:
            psi = math.atan2(-r[2, 0], r[2, 2])  # the distal phalanx's angle below x_B: θ2 + θ3 + θ4
            expected = t2 + (1.0 + kappa) * t3  # a curled finger turns it past π: take the turn nearest this
            psi += 2.0 * math.pi * np.round((expected - psi) / (2.0 * math.pi))
            t2, t3, consistent[i] = _fuse(t3, beta, psi, delta, d1, d2, d3, kappa, s_pos, s_rot, s_coupling)
        theta[i, 0], theta[i, 1], theta[i, 2], theta[i, 3] = t1, t2, t3, kappa * t3
        behind[i] = back
