"""Arc fitting: where a finger's base is, from its fingertip swept about it with the finger kept straight.

The tip stays on a sphere about the base (radius: the finger's length) and, for a sweep about one axis, in
one plane through the base. Three steps, each a linear least-squares problem:

1. The plane z = a0·x + a1·y + a2 (minimising Σ(a0 X + a1 Y + a2 − Z)²). That form cannot hold a plane
   parallel to z, and near it the fit is ill-conditioned (vertical residuals of a steep plane): when the
   plane's normal is within ``STEEP_DEG`` of horizontal, or the design matrix is close to singular, the plane
   is fitted by SVD instead (the normal is the direction of least spread of the centred points). Both give
   a plane n·p = e.
2. The sphere x² + y² + z² + a x + b y + c z + d = 0 whose centre (−a/2, −b/2, −c/2) lies on that plane:
   n·(a, b, c) + 2e = 0 (for the z-form: a0·a + a1·b − c − 2a2 = 0). Minimising Σ e_j², e_j = X² + Y² + Z²
   + a X + b Y + c Z + d, under it is one linear KKT system (a Lagrange multiplier).
3. The base P = (−a/2, −b/2, −c/2), the length L = √(|P|² − d).

Then a few Gauss–Newton steps on the geometric distances ‖p − P‖ − L, with P kept on the plane, remove the
algebraic fit's pull toward a smaller circle on short arcs (kept only where they lower the geometric cost).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handretarget.errors import InvalidInput

STEEP_DEG = 80.0  # a plane steeper than this is fitted by SVD (the z-form's residuals are then near-horizontal)
MIN_POINTS = 5


@dataclass(frozen=True)
class Plane:
    normal: np.ndarray  # (3,) unit
    offset: float  # n·p = offset
    method: str  # "z-form" or "svd"
    condition: float  # of the z-form's design matrix (inf when not used for lack of rank)


@dataclass(frozen=True)
class ArcFit:
    p_W_base: np.ndarray  # (3,) m, the sphere's centre in the device frame {W}
    length: float  # m, the sphere's radius
    plane: Plane
    residual_rms: float  # m, RMS of |‖p − P‖ − L|
    out_of_plane_rms: float  # m, RMS distance of the points from the plane
    span_deg: float  # the arc's angle about the base
    kkt_condition: float
    base_std_m: float  # how well the points fix the base: σ of P from the fit's own residuals (linearised)
    sweep_sign: float  # +1 if the sweep turns right-handed about ``plane.normal``, −1 if the other way


def check_points(points, name: str) -> np.ndarray:
    """(N, 3) metres, or (N, 4, 4) poses whose positions are taken → (N, 3); InvalidInput naming the problem."""
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"{name}: not a numeric array ({exc})") from None
    if p.ndim == 3 and p.shape[1:] == (4, 4):
        p = p[:, :3, 3]
    if p.ndim != 2 or p.shape[1] != 3:
        raise InvalidInput(f"{name}: expected (N, 3) positions or (N, 4, 4) poses, got {np.shape(points)}")
    if not np.isfinite(p).all():
        raise InvalidInput(f"{name}: {int((~np.isfinite(p)).any(-1).sum())} point(s) hold NaN or inf")
    if len(p) < MIN_POINTS:
        raise InvalidInput(f"{name}: {len(p)} points; an arc needs at least {MIN_POINTS}")
    spread = np.linalg.svd(p - p.mean(0), compute_uv=False)
    if spread[1] < 1e-6 * max(spread[0], 1e-12) or spread[0] < 1e-6:
        raise InvalidInput(f"{name}: the points are collinear (or all one point): no arc to fit")
    return p


def fit_plane(p: np.ndarray) -> Plane:
    """p (N, 3) → the arc's plane; see step 1 of the module docstring."""
    centred = p - p.mean(0)
    n_svd = np.linalg.svd(centred, full_matrices=False)[2][-1]
    A = np.column_stack([p[:, 0], p[:, 1], np.ones(len(p))])
    condition = float(np.linalg.cond(A))
    steep = abs(n_svd[2]) < np.cos(np.radians(STEEP_DEG))
    if steep or not np.isfinite(condition) or condition > 1e8:
        return Plane(n_svd, float(n_svd @ p.mean(0)), "svd", condition)
    (a0, a1, a2), *_ = np.linalg.lstsq(A, p[:, 2], rcond=None)
    n = np.array([a0, a1, -1.0])
    scale = np.linalg.norm(n)
    return Plane(n / scale, float(-a2 / scale), "z-form", condition)


def fit_sphere_on_plane(p: np.ndarray, plane: Plane) -> tuple[np.ndarray, float, float]:
    """p (N, 3) → (centre (3,), radius, the KKT matrix's condition); see step 2."""
    A = np.column_stack([p, np.ones(len(p))])  # e = A·(a, b, c, d) + |p|²
    s = (p * p).sum(1)
    g = np.append(plane.normal, 0.0)
    K = np.zeros((5, 5))
    K[:4, :4] = 2.0 * A.T @ A
    K[:4, 4] = K[4, :4] = g
    rhs = np.append(-2.0 * A.T @ s, -2.0 * plane.offset)
    a, b, c, d = np.linalg.solve(K, rhs)[:4]
    centre = -0.5 * np.array([a, b, c])
    r2 = centre @ centre - d
    if not r2 > 0:
        raise InvalidInput("arc: the fitted sphere has no positive radius; the points do not lie on an arc")
    return centre, float(np.sqrt(r2)), float(np.linalg.cond(K))


def fit_arc(points, name: str = "arc") -> ArcFit:
    """Fingertip positions of one sweep, in time order → the base, the length and the fit's quality."""
    return fit_points(check_points(points, name))


def fit_points(p: np.ndarray) -> ArcFit:
    """``fit_arc`` on points ``check_points`` has already read, (N, 3)."""
    plane = fit_plane(p)
    centre, radius, kkt = fit_sphere_on_plane(p, plane)
    centre, radius = _refine(p, plane, centre, radius)
    v = p - centre
    v_in = v - np.outer(v @ plane.normal, plane.normal)
    e1 = v_in[0] / max(np.linalg.norm(v_in[0]), 1e-12)
    e2 = np.cross(plane.normal, e1)
    angle = np.unwrap(np.arctan2(v_in @ e2, v_in @ e1))
    farthest = angle[np.argmax(np.abs(angle))]  # the sweep's direction: where it got to, not where it lingered
    residual = np.linalg.norm(v, axis=1) - radius
    return ArcFit(
        p_W_base=centre,
        length=radius,
        plane=plane,
        residual_rms=float(np.sqrt(np.mean(residual**2))),
        out_of_plane_rms=float(np.sqrt(np.mean((p @ plane.normal - plane.offset) ** 2))),
        span_deg=float(np.degrees(angle.max() - angle.min())),
        kkt_condition=kkt,
        base_std_m=_base_std(v_in, e1, e2, float(np.sqrt(np.mean(residual**2)))),
        sweep_sign=1.0 if farthest >= 0 else -1.0,
    )


def _refine(p: np.ndarray, plane: Plane, centre: np.ndarray, radius: float) -> tuple[np.ndarray, float]:
    """Gauss–Newton on the geometric residuals ‖p − P‖ − L (P kept on the plane) from the algebraic fit. The
    algebraic error e_j weighs points by their distance from the centre and pulls a short arc's circle
    inward; the geometric fit does not. Kept only if it lowers the geometric cost."""
    n = plane.normal
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    origin = plane.offset * n
    xy = np.column_stack([(p - origin) @ e1, (p - origin) @ e2])
    c, L = np.array([(centre - origin) @ e1, (centre - origin) @ e2]), radius

    def cost(c, L):
        return float(((np.linalg.norm(xy - c, axis=1) - L) ** 2).sum())

    best = cost(c, L)
    for _ in range(20):
        d = xy - c
        rho = np.maximum(np.linalg.norm(d, axis=1), 1e-12)
        J = np.column_stack([-d / rho[:, None], -np.ones(len(rho))])
        step = np.linalg.lstsq(J, -(rho - L), rcond=None)[0]
        c_new, L_new = c + step[:2], L + step[2]
        new = cost(c_new, L_new)
        if not new < best:
            break
        c, L, best = c_new, L_new, new
        if np.abs(step).max() < 1e-12:
            break
    return origin + c[0] * e1 + c[1] * e2, float(abs(L))


def _base_std(v_in: np.ndarray, e1: np.ndarray, e2: np.ndarray, sigma: float) -> float:
    """σ of the fitted base within the plane: the circle fit's linearised covariance σ²(JᵀJ)⁻¹, J the
    derivatives of the residuals ‖p − P‖ − L by (P in the plane, L). A short arc leaves P free along its
    chord's normal, which the span measured about a misplaced centre does not show."""
    u = np.column_stack([v_in @ e1, v_in @ e2])
    u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-12)
    J = np.column_stack([-u, -np.ones(len(u))])
    JtJ = J.T @ J
    if np.linalg.cond(JtJ) > 1e12:
        return float("inf")
    return float(sigma * np.sqrt(np.trace(np.linalg.inv(JtJ)[:2, :2])))
