"""The same objective and solver as ``handretarget.objective.cost`` + ``handretarget.solver.lm``, compiled for the CPU.

torch pays a fixed dispatch cost on every op, and one Newton step of this objective is a few hundred ops on
16×16 matrices: a single frame costs far more in torch than its arithmetic. These numba loops do the
identical arithmetic (the tests hold both paths to 1e-6 rad), one frame per call for streaming and ``prange``
over frames for batches. The torch path stays the reference and the path
for GPUs.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from handretarget.objective.params import ObjectiveParams
from handretarget.objective.targets import Targets, VectorSet
from handretarget.robot.kinematics import KinematicModel
from handretarget.solver.params import SolverParams

_TINY = 1e-12


class KernelModel(NamedTuple):
    """A KinematicModel and VectorSet as flat float64/int64 arrays (qpos order where it says so): the one record
    the kernels take for the robot and its vector set. N joints (qpos), S slots (N plus the mimic joints, see
    ``handretarget.robot.kinematics``), P points, V vectors."""

    slot_q: np.ndarray  # (S,) qpos column driving each slot
    slot_mult: np.ndarray  # (S,) θ_s = slot_mult·q[slot_q] + slot_offset
    slot_offset: np.ndarray  # (S,)
    parent: np.ndarray  # (S,) frame index of each slot's parent (0 = root, 1 + slot)
    T_wrist_root: np.ndarray  # (4, 4) the URDF root in the robot wrist frame
    T_parent_joint: np.ndarray  # (S, 4, 4) each joint frame in its parent frame at q = 0
    K: np.ndarray  # (S, 3, 3) skew(axis)
    K2: np.ndarray  # (S, 3, 3) skew(axis)²
    axis: np.ndarray  # (S, 3) unit axis in the joint frame
    prismatic: np.ndarray  # (S,) bool
    point_frame: np.ndarray  # (P,) frame each point rides on
    p_frame_point: np.ndarray  # (P, 3) each point in its frame
    ancestor: np.ndarray  # (P, S): 1 where the slot's joint moves the point
    upstream: np.ndarray  # (S, S): 1 where slot a is revolute and b or an ancestor of b
    head: np.ndarray  # (V,) point index of each vector's head
    tail: np.ndarray  # (V,) point index of each vector's tail
    cols: np.ndarray  # (V, N) the joints that move each vector (first ncols[v] entries): the sparsity of J_r
    ncols: np.ndarray  # (V,)
    floor: np.ndarray  # (V,) m: a keep-apart row's least distance (0: a target vector); its weight is the
    # frame's ``weight`` of that row
    lower: np.ndarray  # (N,)
    upper: np.ndarray  # (N,)


class FrameTargets(NamedTuple):
    """What one frame matches (``handretarget.objective.targets.Targets``' arrays), or B frames with a leading axis."""

    target: np.ndarray  # (V, 3) m, robot wrist frame
    weight: np.ndarray  # (V,)
    direction: np.ndarray  # (V, 3)
    q_ref: np.ndarray  # (N,)
    angle_weight: np.ndarray  # (V,)


class Settings(NamedTuple):
    """The solver's stopping and damping settings, and the angle smoothing δ."""

    delta: float
    mu0: float
    mu_max: float
    xtol: float
    ftol: float
    gtol: float
    max_iters: int


def pack(model: KinematicModel, vectors: VectorSet) -> KernelModel:
    n = model.n_joints
    parent = np.zeros(model.n_slots, dtype=np.int64)
    for first, end, frames in model.levels:
        if frames is None:  # contiguous: the previous level's frames in order, or all the root
            prev = [0] * (end - first) if first == 0 else list(range(first - (end - first) + 1, first + 1))
            parent[first:end] = prev
        else:
            parent[first:end] = frames.cpu().numpy()
    D = vectors.D_robot.cpu().numpy()
    slot_q = model.slot_q.cpu().numpy().astype(np.int64)
    ancestor_slot = np.ascontiguousarray(model.ancestor.cpu().numpy(), dtype=np.float64)
    ancestor_q = ancestor_slot @ (model.slot_map.cpu().numpy() != 0)  # (P, N): > 0 where the column moves it

    def f64(x):
        return np.ascontiguousarray(x.detach().cpu().numpy(), dtype=np.float64)

    head, tail = np.argmax(D > 0, axis=1).astype(np.int64), np.argmax(D < 0, axis=1).astype(np.int64)
    moves = (ancestor_q[head] + ancestor_q[tail]) > 0
    cols = np.zeros((len(head), n), dtype=np.int64)
    ncols = moves.sum(1).astype(np.int64)
    for v in range(len(head)):
        cols[v, : ncols[v]] = np.flatnonzero(moves[v])
    return KernelModel(
        slot_q=slot_q,
        slot_mult=f64(model.slot_mult),
        slot_offset=f64(model.slot_offset),
        parent=parent,
        T_wrist_root=f64(model.T_wrist_root),
        T_parent_joint=f64(model.T_parent_joint),
        K=f64(model.K[:, :3, :3]),
        K2=f64(model.K2[:, :3, :3]),
        axis=f64(model.axis),
        prismatic=model.prismatic.cpu().numpy().astype(np.bool_),
        point_frame=model.point_frame.cpu().numpy().astype(np.int64),
        p_frame_point=f64(model.p_frame_point[:, :3]),
        ancestor=ancestor_slot,
        upstream=f64(model.upstream),
        head=head,
        tail=tail,
        cols=cols,
        ncols=ncols,
        floor=f64(vectors.floor),
        lower=f64(model.lower),
        upper=f64(model.upper),
    )


@nb.njit(cache=True, nogil=True)
def _forward(q, m):  # q first, as every kernel here
    """Forward kinematics of the robot ``m`` at q (N,): each slot's world axis ω (S, 3) and origin (S, 3), and
    the points (P, 3), all in the wrist frame."""
    slot_q, parent, T_wrist_root, T_parent_joint = m.slot_q, m.parent, m.T_wrist_root, m.T_parent_joint
    K, K2, axis, prismatic, point_frame, p_frame_point = m.K, m.K2, m.axis, m.prismatic, m.point_frame, m.p_frame_point
    S = slot_q.shape[0]
    P = point_frame.shape[0]
    frames = np.empty((S + 1, 4, 4))
    frames[0] = T_wrist_root
    omega = np.zeros((S, 3))
    origin = np.zeros((S, 3))
    Tj = np.empty((4, 4))
    R = np.empty((3, 3))
    for s in range(S):
        Tp = frames[parent[s]]
        for i in range(4):
            for j in range(4):
                acc = 0.0
                for k in range(4):
                    acc += Tp[i, k] * T_parent_joint[s, k, j]
                Tj[i, j] = acc
        qs = m.slot_mult[s] * q[slot_q[s]] + m.slot_offset[s]
        for i in range(3):
            omega[s, i] = Tj[i, 0] * axis[s, 0] + Tj[i, 1] * axis[s, 1] + Tj[i, 2] * axis[s, 2]
        out = frames[s + 1]
        out[3, 0] = 0.0
        out[3, 1] = 0.0
        out[3, 2] = 0.0
        out[3, 3] = 1.0
        if prismatic[s]:
            for i in range(3):
                for j in range(3):
                    out[i, j] = Tj[i, j]
                out[i, 3] = Tj[i, 3] + omega[s, i] * qs
        else:
            sn, cs = math.sin(qs), math.cos(qs)
            for i in range(3):
                for j in range(3):
                    R[i, j] = sn * K[s, i, j] + (1.0 - cs) * K2[s, i, j]
                R[i, i] += 1.0
            for i in range(3):
                for j in range(3):
                    out[i, j] = Tj[i, 0] * R[0, j] + Tj[i, 1] * R[1, j] + Tj[i, 2] * R[2, j]
                out[i, 3] = Tj[i, 3]
        for i in range(3):
            origin[s, i] = out[i, 3]
    p = np.empty((P, 3))
    for a in range(P):
        F = frames[point_frame[a]]
        for i in range(3):
            pt = p_frame_point[a]
            p[a, i] = F[i, 0] * pt[0] + F[i, 1] * pt[1] + F[i, 2] * pt[2] + F[i, 3]
    return omega, origin, p


@nb.njit(cache=True, nogil=True)
def forward_points(q: np.ndarray, m: KernelModel) -> np.ndarray:
    """The robot's points (T, P, 3) at q (T, N), wrist frame: what a mapper needs of the kinematics outside a
    solve."""
    out = np.empty((q.shape[0], m.point_frame.shape[0], 3))
    for t in range(q.shape[0]):
        out[t] = _forward(q[t], m)[2]
    return out


@nb.njit(cache=True, nogil=True)
def _evaluate(q, m, f, gamma, delta, want_derivatives, grad, H, G):
    """Cost at q (N,) of the robot ``m`` (KernelModel) on one frame's targets ``f`` (FrameTargets); with
    ``want_derivatives`` also fills grad (N,), H (N, N) and G (N, N) in place."""
    slot_q, prismatic, ancestor, upstream, head, tail = m.slot_q, m.prismatic, m.ancestor, m.upstream, m.head, m.tail
    cols, ncols, floor = m.cols, m.ncols, m.floor
    target, weight, direction, q_ref, lam = f
    N = q.shape[0]
    P = m.point_frame.shape[0]
    V = head.shape[0]
    omega, origin, p = _forward(q, m)

    cost = 0.0
    e = np.empty((V, 3))
    u = np.empty((V, 3))
    n_r = np.empty(V)
    cos_t = np.empty(V)
    sin_t = np.empty(V)
    theta = np.empty(V)
    needed = np.zeros(P, dtype=np.bool_)  # points some term's derivative uses
    for v in range(V):
        if floor[v] > 0.0:  # keep-apart row: weight[v]·max(0, m − n)², no angle; most are far apart
            h, t = head[v], tail[v]
            dx, dy, dz = p[h, 0] - p[t, 0], p[h, 1] - p[t, 1], p[h, 2] - p[t, 2]
            nn = dx * dx + dy * dy + dz * dz
            if nn >= floor[v] * floor[v]:
                n_r[v] = math.inf  # read as "apart" by the derivatives
                continue
            n = max(math.sqrt(nn), _TINY)
            n_r[v] = n
            u[v, 0], u[v, 1], u[v, 2] = dx / n, dy / n, dz / n
            cost += weight[v] * (floor[v] - n) * (floor[v] - n)
            needed[h] = True
            needed[t] = True
            continue
        sq = 0.0
        nn = 0.0
        for i in range(3):
            r_i = p[head[v], i] - p[tail[v], i]
            e[v, i] = r_i - target[v, i]
            sq += e[v, i] * e[v, i]
            u[v, i] = r_i
            nn += r_i * r_i
        n = max(math.sqrt(nn), _TINY)
        n_r[v] = n
        for i in range(3):
            u[v, i] /= n
        needed[head[v]] = True
        needed[tail[v]] = True
        c = u[v, 0] * direction[v, 0] + u[v, 1] * direction[v, 1] + u[v, 2] * direction[v, 2]
        x = u[v, 1] * direction[v, 2] - u[v, 2] * direction[v, 1]
        y = u[v, 2] * direction[v, 0] - u[v, 0] * direction[v, 2]
        z = u[v, 0] * direction[v, 1] - u[v, 1] * direction[v, 0]
        s_ = math.sqrt(x * x + y * y + z * z)
        cos_t[v] = c
        sin_t[v] = s_
        th = math.atan2(s_, c)
        theta[v] = th
        cost += weight[v] * sq + lam[v] * (math.sqrt(th * th + delta * delta) - delta)
    for j in range(N):
        d = q[j] - q_ref[j]
        cost += gamma * d * d
    if not want_derivatives:
        return cost

    # point Jacobians per slot Js[a, :, s] = ∂p_a/∂θ_s, and per qpos column J[a, :, col] = Σ_s mult_s·Js
    NS = slot_q.shape[0]
    slot_mult = m.slot_mult
    Js = np.zeros((P, 3, NS))
    J = np.zeros((P, 3, N))
    for a in range(P):
        if not needed[a]:  # only on keep-apart rows that are far enough apart: no derivative needs it
            continue
        for s in range(NS):
            if ancestor[a, s] == 0.0:
                continue
            if prismatic[s]:
                for i in range(3):
                    Js[a, i, s] = omega[s, i]
            else:
                lx = p[a, 0] - origin[s, 0]
                ly = p[a, 1] - origin[s, 1]
                lz = p[a, 2] - origin[s, 2]
                Js[a, 0, s] = omega[s, 1] * lz - omega[s, 2] * ly
                Js[a, 1, s] = omega[s, 2] * lx - omega[s, 0] * lz
                Js[a, 2, s] = omega[s, 0] * ly - omega[s, 1] * lx
            col = slot_q[s]
            for i in range(3):
                J[a, i, col] += slot_mult[s] * Js[a, i, s]
    for i in range(N):
        grad[i] = 2.0 * gamma * (q[i] - q_ref[i])
        for j in range(N):
            H[i, j] = 0.0
            G[i, j] = 0.0
    S = np.zeros((P, 3))
    Jr = np.empty((3, N))
    Ju = np.empty(N)
    Jw = np.empty(N)
    Jb = np.empty(N)
    w_ = np.empty(3)
    b_ = np.empty(3)
    for v in range(V):
        nc = ncols[v]
        if floor[v] > 0.0 and n_r[v] >= floor[v]:
            continue  # a keep-apart row far enough apart: no term at all
        for c in range(nc):
            col = cols[v, c]
            for i in range(3):
                Jr[i, c] = J[head[v], i, col] - J[tail[v], i, col]
        if floor[v] > 0.0:  # keep-apart: w·(m − n)², its exact Hessian and Gauss–Newton part
            n = n_r[v]
            gap = floor[v] - n
            w2 = 2.0 * weight[v]
            for c in range(nc):
                Ju[c] = u[v, 0] * Jr[0, c] + u[v, 1] * Jr[1, c] + u[v, 2] * Jr[2, c]
                grad[cols[v, c]] -= w2 * gap * Ju[c]
            for i in range(3):
                S[head[v], i] -= w2 * gap * u[v, i]
                S[tail[v], i] += w2 * gap * u[v, i]
            for ci in range(nc):
                i = cols[v, ci]
                for cj in range(nc):
                    j = cols[v, cj]
                    uu = Ju[ci] * Ju[cj]
                    rr = Jr[0, ci] * Jr[0, cj] + Jr[1, ci] * Jr[1, cj] + Jr[2, ci] * Jr[2, cj]
                    H[i, j] += w2 * ((1.0 + gap / n) * uu - gap / n * rr)
                    G[i, j] += w2 * uu
            continue
        th = theta[v]
        s_hat = max(sin_t[v], _TINY)
        for i in range(3):
            w_[i] = (direction[v, i] - cos_t[v] * u[v, i]) / s_hat
        b_[0] = u[v, 1] * w_[2] - u[v, 2] * w_[1]
        b_[1] = u[v, 2] * w_[0] - u[v, 0] * w_[2]
        b_[2] = u[v, 0] * w_[1] - u[v, 1] * w_[0]
        root = max(math.sqrt(th * th + delta * delta), _TINY)
        a_ = th / root
        n = n_r[v]
        w2 = 2.0 * weight[v]
        for c in range(nc):
            Ju[c] = u[v, 0] * Jr[0, c] + u[v, 1] * Jr[1, c] + u[v, 2] * Jr[2, c]
            Jw[c] = w_[0] * Jr[0, c] + w_[1] * Jr[1, c] + w_[2] * Jr[2, c]
            Jb[c] = b_[0] * Jr[0, c] + b_[1] * Jr[1, c] + b_[2] * Jr[2, c]
            gq = -Jw[c] / n
            grad[cols[v, c]] += w2 * (e[v, 0] * Jr[0, c] + e[v, 1] * Jr[1, c] + e[v, 2] * Jr[2, c]) + lam[v] * a_ * gq
        for i in range(3):
            sv = w2 * e[v, i] - lam[v] * a_ / n * w_[i]
            S[head[v], i] += sv
            S[tail[v], i] -= sv
        g_rows = lam[v] / root
        a_n2 = lam[v] * a_ / (n * n)
        tos = th / s_hat if sin_t[v] > 1e-6 else 1.0
        curv_b = lam[v] * tos * cos_t[v] / (root * n * n)
        curv_t = lam[v] * delta * delta / (root * root * root)
        for ci in range(nc):
            i = cols[v, ci]
            gi = -Jw[ci] / n
            for cj in range(nc):
                j = cols[v, cj]
                gj = -Jw[cj] / n
                hd = w2 * (Jr[0, ci] * Jr[0, cj] + Jr[1, ci] * Jr[1, cj] + Jr[2, ci] * Jr[2, cj])
                H[i, j] += hd + a_n2 * (Ju[ci] * Jw[cj] + Jw[ci] * Ju[cj]) + curv_b * Jb[ci] * Jb[cj] + curv_t * gi * gj
                G[i, j] += hd + g_rows * gi * gj
    # second-order kinematics: Σ_P S_P·(ω_a × Js_P[:, b]) for slot a upstream of slot b, into the columns
    # that drive them, scaled by both multipliers
    C = np.zeros((NS, 3))
    for a in range(P):
        if not needed[a]:
            continue
        for s in range(NS):
            C[s, 0] += Js[a, 1, s] * S[a, 2] - Js[a, 2, s] * S[a, 1]
            C[s, 1] += Js[a, 2, s] * S[a, 0] - Js[a, 0, s] * S[a, 2]
            C[s, 2] += Js[a, 0, s] * S[a, 1] - Js[a, 1, s] * S[a, 0]
    for sa in range(NS):
        for sb in range(NS):
            if upstream[sa, sb] != 0.0:
                x = slot_mult[sa] * slot_mult[sb] * (omega[sa, 0] * C[sb, 0] + omega[sa, 1] * C[sb, 1]
                                                     + omega[sa, 2] * C[sb, 2])  # fmt: skip
                i, j = slot_q[sa], slot_q[sb]
                H[i, j] += x
                if sa != sb:
                    H[j, i] += x
    for i in range(N):
        H[i, i] += 2.0 * gamma
        G[i, i] += 2.0 * gamma
    return cost


@nb.njit(cache=True, nogil=True)
def _cholesky_solve(A, g, step):
    """Solve A·step = −g by Cholesky in place of A; False if A is not positive definite."""
    N = A.shape[0]
    for j in range(N):
        d = A[j, j]
        for k in range(j):
            d -= A[j, k] * A[j, k]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        A[j, j] = d
        for i in range(j + 1, N):
            x = A[i, j]
            for k in range(j):
                x -= A[i, k] * A[j, k]
            A[i, j] = x / d
    for i in range(N):
        x = -g[i]
        for k in range(i):
            x -= A[i, k] * step[k]
        step[i] = x / A[i, i]
    for i in range(N - 1, -1, -1):
        x = step[i]
        for k in range(i + 1, N):
            x -= A[k, i] * step[k]
        step[i] = x / A[i, i]
    return True


@nb.njit(cache=True, nogil=True)
def _solve_frame(q0, m, f, gamma, st, q_out):
    """One frame of the projected Levenberg–Marquardt of ``handretarget.solver.lm.solve`` from q0 (N,): the robot ``m``
    (KernelModel), the frame's targets ``f`` (FrameTargets), ``st`` (Settings); returns (cost, iters, ok)."""
    lower, upper = m.lower, m.upper
    delta, mu0, mu_max, xtol, ftol, gtol, max_iters = st
    N = q0.shape[0]
    q = np.empty(N)
    for i in range(N):
        q[i] = min(max(q0[i], lower[i]), upper[i])
    grad, H, G = np.empty(N), np.empty((N, N)), np.empty((N, N))
    grad_n, H_n, G_n = np.empty(N), np.empty((N, N)), np.empty((N, N))
    cost = _evaluate(q, m, f, gamma, delta, True, grad, H, G)
    finite = math.isfinite(cost)
    converged = not finite
    mu = mu0
    iters = 0
    free = np.empty(N)
    g_free = np.empty(N)
    A = np.empty((N, N))
    step = np.empty(N)
    q_new = np.empty(N)
    for _ in range(max_iters):
        if converged:
            break
        iters += 1
        for i in range(N):
            pinned = (q[i] <= lower[i] + 1e-12 and grad[i] > 0) or (q[i] >= upper[i] - 1e-12 and grad[i] < 0)
            free[i] = 0.0 if pinned else 1.0
            g_free[i] = grad[i] * free[i]
        ok = False
        for attempt in range(2):
            M = H if attempt == 0 else G
            for i in range(N):
                for j in range(N):
                    A[i, j] = M[i, j] * free[i] * free[j]
                A[i, i] += mu * (G[i, i] + 1e-9) * free[i] + (1.0 - free[i])
            if _cholesky_solve(A, g_free, step):
                ok = True
                break
        accept = False
        moved = math.inf
        cost_new = math.nan
        if ok:
            moved = 0.0
            for i in range(N):
                q_new[i] = min(max(q[i] + step[i], lower[i]), upper[i])
                moved = max(moved, abs(q_new[i] - q[i]))
            cost_new = _evaluate(q_new, m, f, gamma, delta, True, grad_n, H_n, G_n)
            accept = math.isfinite(cost_new) and cost_new < cost
        small = moved <= xtol or (accept and (cost - cost_new) <= ftol * abs(cost))
        stationary = True
        for i in range(N):
            if abs(g_free[i]) > gtol:
                stationary = False
        if accept:
            q[:] = q_new
            grad[:] = grad_n
            H[:, :] = H_n
            G[:, :] = G_n
            cost = cost_new
            mu = max(mu * 0.3, 1e-12)
        else:
            mu = min(mu * 10.0, mu_max)
        saturated = (not accept) and mu >= mu_max
        converged = small or stationary or saturated
    q_out[:] = q
    return cost, iters, converged and finite


@nb.njit(cache=True, nogil=True, parallel=True)
def _solve_batch(q0, m, tg, gamma, st, q_out, cost_out, iters_out, conv_out):
    """B independent frames (``tg``: FrameTargets with a leading B axis) in parallel."""
    for b in nb.prange(q0.shape[0]):
        f = FrameTargets(tg.target[b], tg.weight[b], tg.direction[b], tg.q_ref[b], tg.angle_weight[b])
        c, it, ok = _solve_frame(q0[b], m, f, gamma, st, q_out[b])
        cost_out[b] = c
        iters_out[b] = it
        conv_out[b] = ok


@nb.njit(cache=True, nogil=True, parallel=True)
def _solve_runs(q0, bounds, smooth, m, tg, gamma, st, q_out, cost_out, iters_out, conv_out):
    """Runs ``bounds[r] .. bounds[r+1]`` in parallel; within a run each frame starts from the previous
    frame's answer (the first from its q0 row) and is pulled toward it by ``smooth``·‖q − previous‖²,
    carried as γ' = γ + smooth, q_ref' = (γ·q_ref + smooth·previous) / γ': the streaming session's arithmetic
    (``handretarget.solver.backend.Backend.follow``), frame for frame."""
    g_next = gamma + smooth
    for r in nb.prange(bounds.shape[0] - 1):
        start = q0[bounds[r]]
        ref = np.empty(q0.shape[1])
        for b in range(bounds[r], bounds[r + 1]):
            g = gamma
            ref[:] = tg.q_ref[b]
            if b > bounds[r] and g_next > 0.0:
                g = g_next
                ref[:] = (gamma * tg.q_ref[b] + smooth * start) / g_next
            f = FrameTargets(tg.target[b], tg.weight[b], tg.direction[b], ref, tg.angle_weight[b])
            c, it, ok = _solve_frame(start, m, f, g, st, q_out[b])
            if np.isfinite(q_out[b]).all():
                start = q_out[b]
            else:  # as a streaming session: keep the start (the previous answer), marked failed
                q_out[b, :] = start
                ok = False
            cost_out[b] = c
            iters_out[b] = it
            conv_out[b] = ok


def solve_compiled(
    m: KernelModel,
    targets: Targets,
    q0: np.ndarray,
    objective: ObjectiveParams,
    solver: SolverParams,
    max_iters: int,
    runs: np.ndarray | None = None,
    gamma: float | None = None,
):
    """Solve B frames with numpy targets (``build_targets`` on numpy input); in parallel when B > 1, and
    without the thread pool's start-up for a single (streaming) frame. ``runs`` (R + 1,) int: solve the
    frames as R sequences ``runs[r] .. runs[r+1]``, each frame warm-started from the one before it (q0 is
    used at each run's first frame; from the second on, ``objective.smoothness`` pulls toward the previous
    answer, as in a streaming session). ``gamma`` replaces ``objective.gamma``.

    q0 (B, N) → (q (B, N), cost (B,), iterations (B,), converged (B,)).
    """
    tg = FrameTargets(*(np.ascontiguousarray(x, dtype=np.float64) for x in (
        targets.target, targets.weight, targets.direction, targets.q_ref, targets.angle_weight)))  # fmt: skip
    q0 = np.ascontiguousarray(np.broadcast_to(q0, (tg.target.shape[0], m.lower.shape[0])), dtype=np.float64)
    B = q0.shape[0]
    q_out = np.empty_like(q0)
    cost, iters, conv = np.empty(B), np.empty(B, dtype=np.int64), np.empty(B, dtype=np.bool_)
    s = solver
    st = Settings(objective.angle_smoothing, s.mu0, s.mu_max, s.xtol, s.ftol, s.gtol, max_iters)
    g = objective.gamma if gamma is None else gamma
    if runs is not None:
        bounds = np.ascontiguousarray(runs, dtype=np.int64)
        _solve_runs(q0, bounds, objective.smoothness, m, tg, g, st, q_out, cost, iters, conv)
    elif B == 1:
        f = FrameTargets(*(x[0] for x in tg))
        cost[0], iters[0], conv[0] = _solve_frame(q0[0], m, f, g, st, q_out[0])
    else:
        _solve_batch(q0, m, tg, g, st, q_out, cost, iters, conv)
    return q_out, cost, iters, conv
