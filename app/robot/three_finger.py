"""Three-finger hand (space teleoperation): D-H geometry, closed-form FK and IK per finger, palm layout.

Each finger has 3 revolute joints: joint 1 abduction/adduction at the base, joints 2 and 3 flexion/extension.
Standard D-H, ``A_i = Rot_z(θi)·Trans_z(d)·Trans_x(a)·Rot_x(α)``, ``T_base_tip = A1·A2·A3``.

D-H reading. The table as given puts α = −90° on link 2: (θ1, 0, l1, 0), (θ2, −90°, l2, 0), (θ3, 0, l3, 0).
Multiplied out, that makes joint 2's axis z1 equal to joint 1's axis z0 (two joints turning in one plane) and
joint 3's axis perpendicular to both, with ``p_z = −l3 sin θ3``: it does not give the closed form below
(5.6 cm off at θ = (0.3, 0.7, 0.5) rad; ``tests/robot/test_three_finger.py`` pins this). The closed form

    p_x = cosθ1 (l1 + l2 cosθ2 + l3 cos(θ2+θ3)),  p_y = sinθ1 (...),  p_z = −l2 sinθ2 − l3 sin(θ2+θ3)

is what an abduction joint followed by two parallel flexion joints gives, and it is exactly the product with
α1 = −90°, α2 = α3 = 0 (joints 2 and 3 parallel, perpendicular to joint 1). We use that reading
(``DH_ALPHA_RAD``): the −90° twist sits one row late in the table, as Craig's modified D-H lists α_{i−1} in row
i. Tests hold the D-H product and the closed form equal to 1e-12.

Signs, in the finger's D-H base frame: at θ = 0 the finger points straight along +x; positive θ2, θ3 (flexion)
move the tip toward −z, the palm side, and positive θ1 swings it toward +y. The base frames below turn −z of
every base toward the palm's centre line, so flexion closes the hand.

Dimensions and limits are chosen, not from a datasheet: human-finger scale (proximal ≈ 5 cm, middle+distal
≈ 4 cm), abduction ±30°, flexion to 100° / 110° (human MCP / PIP), 10° of hyperextension.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from handretarget.errors import InvalidInput

N_FINGERS = 3
DH_ALPHA_RAD = (-math.pi / 2, 0.0, 0.0)  # links 1..3; see the module docstring for why not (0, −90°, 0)
SINGULAR_TOL_M = 1e-12  # tip this close to the abduction axis: θ1 is undetermined
LIMIT_TOL_RAD = 1e-10  # an IK angle this far past a limit (rounding) still counts as within it
REACH_TOL = 1e-12  # |cos θ3| up to 1 + this is rounding, not an unreachable target


@dataclass(frozen=True)
class FingerDims:
    """Link lengths (m): l1 abduction→first flexion axis, l2 proximal, l3 distal (to the fingertip)."""

    l1: float
    l2: float
    l3: float

    def __post_init__(self) -> None:
        for name in ("l1", "l2", "l3"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InvalidInput(f"FingerDims.{name}: must be a finite length > 0 m, got {value!r}")


@dataclass(frozen=True)
class JointLimits:
    """Per-joint (θ1, θ2, θ3) bounds, rad, within [−π, π]."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]

    def __post_init__(self) -> None:
        for i, (lo, hi) in enumerate(zip(self.lower, self.upper, strict=True)):
            if not (-math.pi <= lo <= hi <= math.pi):
                raise InvalidInput(f"JointLimits joint {i + 1}: need −π <= lower <= upper <= π, got {lo}, {hi}")


@dataclass(frozen=True)
class IKResult:
    """theta (..., 3) rad; reachable (...,) bool: theta puts the tip on the target within the limits;
    p_reached (..., 3) the tip at theta (same frame as the target); error_m (...,) |p_reached − target|."""

    theta: np.ndarray
    reachable: np.ndarray
    p_reached: np.ndarray
    error_m: np.ndarray


DIMS = FingerDims(l1=0.02, l2=0.05, l3=0.04)
LIMITS = JointLimits(
    lower=(math.radians(-30.0), math.radians(-10.0), math.radians(-10.0)),
    upper=(math.radians(30.0), math.radians(100.0), math.radians(110.0)),
)
NO_LIMITS = JointLimits(lower=(-math.pi,) * 3, upper=(math.pi,) * 3)
FINGER_DIMS = (DIMS,) * N_FINGERS  # fingers 1 (thumb), 2, 3
FINGER_LIMITS = (LIMITS,) * N_FINGERS


def _palm_base(azimuth_rad: float, radius_m: float) -> np.ndarray:
    """A base on the palm face at this azimuth: x = palm normal, z = radially outward, so −z (flexion) points
    at the palm's centre line; y = z × x."""
    c, s = math.cos(azimuth_rad), math.sin(azimuth_rad)
    T = np.eye(4)
    T[:3, 0] = (0.0, 0.0, 1.0)
    T[:3, 1] = (s, -c, 0.0)
    T[:3, 2] = (c, s, 0.0)
    T[:3, 3] = (radius_m * c, radius_m * s, 0.0)
    T[np.abs(T) < 1e-15] = 0.0  # cos(π/2)-sized rounding: exact zeros keep the URDF's numbers clean
    return T


# Palm frame: origin at the centre of the palm face, z its normal (the side the fingers close toward), x from the
# thumb toward fingers 2 and 3. Bases on a 35 mm circle: thumb at 180°, fingers 2 and 3 side by side at ±40°.
BASE_RADIUS_M = 0.035
BASE_AZIMUTH_RAD = (math.pi, math.radians(40.0), math.radians(-40.0))
T_PALM_BASES = np.stack([_palm_base(phi, BASE_RADIUS_M) for phi in BASE_AZIMUTH_RAD])  # (3, 4, 4), finger k at k−1
T_PALM_BASES.setflags(write=False)


def _array(value, field: str, last: int | None = 3) -> np.ndarray:
    x = np.asarray(value, dtype=np.float64)
    if last is not None and (x.ndim == 0 or x.shape[-1] != last):
        raise InvalidInput(f"{field}: expected shape (..., {last}), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InvalidInput(f"{field}: must be finite (no NaN or inf)")
    return x


def _broadcast(x: np.ndarray, shape: tuple[int, ...], field: str) -> np.ndarray:
    try:
        return np.broadcast_to(x, shape)
    except ValueError:
        raise InvalidInput(f"{field}: shape {x.shape} does not broadcast to the targets' {shape}") from None


def dh_matrix(theta, alpha: float, a: float, d: float) -> np.ndarray:
    """Rot_z(θ)·Trans_z(d)·Trans_x(a)·Rot_x(α): (..., 4, 4) for theta (...,), all four broadcast together."""
    th, al, a_, d_ = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (theta, alpha, a, d)))
    ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
    zero, one = np.zeros_like(th), np.ones_like(th)
    rows = (
        (ct, -st * ca, st * sa, a_ * ct),
        (st, ct * ca, -ct * sa, a_ * st),
        (zero, sa, ca, d_),
        (zero, zero, zero, one),
    )
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def finger_transform(theta, dims: FingerDims = DIMS) -> np.ndarray:
    """T_base_tip (..., 4, 4) = A1·A2·A3 for theta (..., 3) rad: the tip frame, x along the distal link."""
    theta = _array(theta, "theta")
    T = dh_matrix(theta[..., 0], DH_ALPHA_RAD[0], dims.l1, 0.0)
    T = T @ dh_matrix(theta[..., 1], DH_ALPHA_RAD[1], dims.l2, 0.0)
    return T @ dh_matrix(theta[..., 2], DH_ALPHA_RAD[2], dims.l3, 0.0)


def _fingertip(theta: np.ndarray, dims: FingerDims) -> np.ndarray:
    t1, t2, t3 = np.moveaxis(theta, -1, 0)
    reach = dims.l1 + dims.l2 * np.cos(t2) + dims.l3 * np.cos(t2 + t3)
    return np.stack([np.cos(t1) * reach, np.sin(t1) * reach, -dims.l2 * np.sin(t2) - dims.l3 * np.sin(t2 + t3)], -1)


def fingertip(theta, dims: FingerDims = DIMS) -> np.ndarray:
    """p_base_tip (..., 3) m, closed form, for theta (..., 3) rad."""
    return _fingertip(_array(theta, "theta"), dims)


def _wrap_near(angle: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """The same angle moved by 2πk into [centre − π, centre + π)."""
    return centre + np.mod(angle - centre + np.pi, 2 * np.pi) - np.pi


def _limit(angle: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """(angle wrapped to the range's side of the circle and clipped into it, whether it was within it).

    Clipping after wrapping to the range's centre gives the bound nearest on the circle, and the tip's distance
    to a target grows with that angular distance for every joint, so the clip is the best single-joint fix."""
    wrapped = _wrap_near(angle, np.asarray(0.5 * (lo + hi)))
    inside = (wrapped >= lo - LIMIT_TOL_RAD) & (wrapped <= hi + LIMIT_TOL_RAD)
    return np.clip(wrapped, lo, hi), inside


def _aim(x: np.ndarray, w: np.ndarray, t3: np.ndarray, dims: FingerDims) -> np.ndarray:
    """θ2 that points the two-link tip (l2, l3 at θ3) at the in-plane point (x, w) from joint 2."""
    return np.arctan2(w, x) - np.arctan2(dims.l3 * np.sin(t3), dims.l2 + dims.l3 * np.cos(t3))


def _candidates(p: np.ndarray, theta1_singular: np.ndarray, dims: FingerDims, limits: JointLimits):
    """The four IK branches (θ1 direct / flipped × elbow ±): theta (..., 4, 3) within limits, exact (..., 4)."""
    lo, hi = limits.lower, limits.upper
    px, py, pz = np.moveaxis(p, -1, 0)
    # θ1: the tip's azimuth about joint 1 (ρ = hypot − l1), or the azimuth ± π with the finger reaching back
    # over its base (ρ = −hypot − l1). On the axis (hypot ≈ 0) every θ1 is a solution: keep the previous one
    # (0 if none was given), clipped into the limits.
    direct = np.arctan2(py, px)
    singular = np.hypot(px, py) < SINGULAR_TOL_M
    direct = np.where(singular, theta1_singular, direct)
    flipped = np.where(singular, theta1_singular, direct + np.pi)
    thetas, exact = [], []
    for t1_raw in (direct, flipped):
        t1, t1_in = _limit(t1_raw, lo[0], hi[0])
        # In the finger plane at t1 (the target's projection on it, if t1 was clipped): x from joint 2 along
        # the finger, w toward the palm side. Two-link IK there.
        x = np.cos(t1) * px + np.sin(t1) * py - dims.l1
        w = -pz
        c3 = (x * x + w * w - dims.l2**2 - dims.l3**2) / (2 * dims.l2 * dims.l3)
        # |c3| > 1: too far (c3 > 1) or too close to joint 2 (c3 < −1). Clipping c3 stretches (θ3 = 0) or folds
        # (θ3 = ±π) the finger, and _aim points it at the target: the nearest point of the annulus l2 ± l3.
        in_reach = np.abs(c3) <= 1 + REACH_TOL
        for elbow in (1.0, -1.0):
            t3, t3_in = _limit(elbow * np.arccos(np.clip(c3, -1.0, 1.0)), lo[2], hi[2])
            # θ3 clipped: re-aim θ2 with the clipped θ3; then θ2 clipped: re-aim θ3 from joint 3 and clip it.
            t2, t2_in = _limit(_aim(x, w, t3, dims), lo[1], hi[1])
            x3, w3 = x - dims.l2 * np.cos(t2), w - dims.l2 * np.sin(t2)
            t3_reaimed, _ = _limit(np.arctan2(w3, x3) - t2, lo[2], hi[2])
            t3 = np.where(t2_in, t3, t3_reaimed)
            thetas.append(np.stack([t1, t2, t3], -1))
            exact.append(t1_in & t2_in & t3_in & in_reach)
    return np.stack(thetas, -2), np.stack(exact, -1)


def inverse(p, dims: FingerDims = DIMS, limits: JointLimits | None = LIMITS, theta_prev=None) -> IKResult:
    """Closed-form IK: p_base_tip (..., 3) m → IKResult; limits None means none (angles in [−π, π]).

    Branches, all four built for every target (``_candidates``) and then one picked:
    - θ1 = atan2(p_y, p_x) with ρ = hypot(p_x, p_y) − l1, or θ1 ± π with ρ = −hypot − l1 (the finger curled
      back past its base, as when the tips meet); a θ1 outside its limits is clipped and the target projected
      onto that finger plane.
    - elbow ±θ3 from cos θ3 = (ρ² + p_z² − l2² − l3²) / (2 l2 l3), θ2 aimed at the target for that θ3.
    - on the abduction axis (hypot < SINGULAR_TOL_M) θ1 is free: theta_prev's θ1, else 0.
    - too far (cos θ3 > 1) or too close (< −1): the finger stretched or folded, aimed along the same direction
      from joint 2: the nearest point of that plane's reach. With θ1 free and l1 >= l2 − l3 (as here) the
      flipped branch reaches the whole hole around joint 2, so "too close" needs θ1's limits.
    - beyond a limit: θ3 clipped, θ2 re-aimed and clipped, then θ3 re-aimed from joint 3 and clipped.

    Of the branches that reach the target within the limits, the one nearest ``theta_prev`` (..., 3) rad
    (default: the middle of the limits) wins: reachable = True. If none does, the branch whose tip lands
    nearest wins, ties going to the one nearest theta_prev: reachable = False, with p_reached and error_m
    saying where the tip went. With a limit hit that is the best clip-and-re-aim, not a global nearest point.
    """
    p = _array(p, "p")
    limits = NO_LIMITS if limits is None else limits
    mid = 0.5 * (np.asarray(limits.lower) + np.asarray(limits.upper))
    supplied = theta_prev is not None
    theta_prev = _broadcast(_array(theta_prev, "theta_prev") if supplied else mid, p.shape, "theta_prev")
    theta1_singular = theta_prev[..., 0] if supplied else np.zeros(p.shape[:-1])
    theta, exact = _candidates(p, theta1_singular, dims, limits)
    error = np.linalg.norm(_fingertip(theta, dims) - p[..., None, :], axis=-1)  # (..., 4)
    delta = _wrap_near(theta - theta_prev[..., None, :], np.zeros(()))
    distance = np.linalg.norm(delta, axis=-1)
    any_exact = exact.any(-1, keepdims=True)
    nearest = error <= error.min(-1, keepdims=True) + REACH_TOL
    eligible = np.where(any_exact, exact, nearest)
    best = np.argmin(np.where(eligible, distance, np.inf), axis=-1)[..., None]
    theta = np.take_along_axis(theta, best[..., None], axis=-2)[..., 0, :]
    p_reached = _fingertip(theta, dims)
    return IKResult(
        theta=theta,
        reachable=np.take_along_axis(exact, best, axis=-1)[..., 0],
        p_reached=p_reached,
        error_m=np.linalg.norm(p_reached - p, axis=-1),
    )


def fingertips_palm(theta, dims: tuple[FingerDims, ...] = FINGER_DIMS, T_palm_bases=T_PALM_BASES) -> np.ndarray:
    """p_palm_tips (..., 3, 3) m, one row per finger, for theta (..., 3 fingers, 3 joints) rad."""
    theta = _array(theta, "theta")
    if theta.ndim < 2 or theta.shape[-2] != N_FINGERS:
        raise InvalidInput(f"theta: expected shape (..., {N_FINGERS}, 3), got {theta.shape}")
    T = np.asarray(T_palm_bases, dtype=np.float64)
    p_base_tips = np.stack([_fingertip(theta[..., k, :], dims[k]) for k in range(N_FINGERS)], -2)
    return np.einsum("kij,...kj->...ki", T[:, :3, :3], p_base_tips) + T[:, :3, 3]


def inverse_palm(
    p_palm_tips,
    dims: tuple[FingerDims, ...] = FINGER_DIMS,
    limits: tuple[JointLimits | None, ...] = FINGER_LIMITS,
    theta_prev=None,
    T_palm_bases=T_PALM_BASES,
) -> IKResult:
    """Targets (..., 3 fingers, 3) m, palm frame → IKResult with theta (..., 3, 3), reachable and error_m
    (..., 3), p_reached (..., 3, 3) in the palm frame. theta_prev (..., 3, 3) rad, optional."""
    p_palm_tips = _array(p_palm_tips, "p_palm_tips")
    if p_palm_tips.ndim < 2 or p_palm_tips.shape[-2] != N_FINGERS:
        raise InvalidInput(f"p_palm_tips: expected shape (..., {N_FINGERS}, 3), got {p_palm_tips.shape}")
    if theta_prev is not None:
        theta_prev = _broadcast(_array(theta_prev, "theta_prev"), p_palm_tips.shape, "theta_prev")
    T = np.asarray(T_palm_bases, dtype=np.float64)
    p_base_tips = np.einsum("kji,...kj->...ki", T[:, :3, :3], p_palm_tips - T[:, :3, 3])
    results = [
        inverse(p_base_tips[..., k, :], dims[k], limits[k], None if theta_prev is None else theta_prev[..., k, :])
        for k in range(N_FINGERS)
    ]
    p_reached = np.einsum("kij,...kj->...ki", T[:, :3, :3], np.stack([r.p_reached for r in results], -2))
    p_reached = p_reached + T[:, :3, 3]
    return IKResult(
        theta=np.stack([r.theta for r in results], -2),
        reachable=np.stack([r.reachable for r in results], -1),
        p_reached=p_reached,
        error_m=np.linalg.norm(p_reached - p_palm_tips, axis=-1),
    )
