"""``build_targets`` compiled, for the compiled backend: the same arithmetic as ``handretarget.objective.targets``
(which stays the definition, and the torch backend's path), without numpy's per-call cost — about thirty
small array operations, which on one streamed frame took longer than its warm-started solve. Streamed frames
and batches go through this one kernel, so a batch of runs is still exactly a streaming session per run."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from handretarget.objective.params import ObjectiveParams
from handretarget.objective.targets import Targets, VectorSet


@nb.njit(cache=True, nogil=True)
def _targets(P, D, R, is_s1, is_s2, s2_fingers, factor, floor_weight, apart_by, V, prm,
             target, weight, angle_weight, direction, distance, s1, s2):  # fmt: skip
    for b in range(P.shape[0]):
        _frame_targets(P[b], D, R, is_s1, is_s2, s2_fingers, factor, floor_weight, apart_by, V, prm, target[b],
                       weight[b], angle_weight[b], direction[b], distance[b], s1[b], s2[b])  # fmt: skip


@nb.njit(cache=True, nogil=True)
def _frame_targets(p, D, R, is_s1, is_s2, s2_fingers, factor, floor_weight, apart_by, V, prm,
                   target, weight, angle_weight, direction, distance, s1, s2):  # fmt: skip
    eps, eta, s_min, s_max, k, c, beta, w_s2, w_s1, w_default, lam = prm
    r_human = np.zeros(3)
    for v in range(V):
        r_human[:] = 0.0
        for j in range(p.shape[0]):
            if D[v, j] != 0.0:
                for a in range(3):
                    r_human[a] += D[v, j] * p[j, a]
        d2 = 0.0
        for i in range(3):
            r = R[i, 0] * r_human[0] + R[i, 1] * r_human[1] + R[i, 2] * r_human[2]
            direction[v, i] = r
            d2 += r * r
        d = math.sqrt(d2)
        scale = 1.0 / max(d, 1e-12)
        for i in range(3):
            direction[v, i] *= scale
        distance[v] = d
        s1[v] = is_s1[v] and d <= eps
    for v in range(V):
        s2[v] = is_s2[v] and s1[s2_fingers[v, 0]] and s1[s2_fingers[v, 1]]
        d = distance[v]
        if s2[v]:
            length, w = eta, w_s2
        elif s1[v]:
            length, w = (s_min + (s_max - s_min) / (1.0 + math.exp(-k * (d - c)))) * d, w_s1
        else:
            length, w = beta * d, w_default
        weight[v] = w * factor[v]
        angle_weight[v] = (0.0 if (s1[v] or s2[v]) else lam) * factor[v]
        for i in range(3):
            target[v, i] = direction[v, i] * length
    for v in range(V, D.shape[0]):  # keep-apart rows: their weight, off while their fingers pinch
        a = apart_by[v]
        weight[v] = 0.0 if (a >= 0 and (s1[a] or s2[a])) else floor_weight[v]


class TargetBuilder:
    """``build(p_wrist (B, 21, 3), q_ref (B, N))`` → the Targets ``build_targets`` gives, numpy float64."""

    def __init__(self, vectors: VectorSet, params: ObjectiveParams):
        v = vectors if isinstance(vectors.D_human, np.ndarray) else vectors.numpy()
        f64 = lambda x: np.ascontiguousarray(x, dtype=np.float64)  # noqa: E731
        self.D, self.R = f64(v.D_human), f64(v.R_robot_human)
        self.is_s1, self.is_s2 = np.ascontiguousarray(v.is_s1, bool), np.ascontiguousarray(v.is_s2, bool)
        self.s2_fingers = np.ascontiguousarray(v.s2_fingers, np.int64)
        self.factor, self.floor_weight = f64(v.factor), f64(v.floor_weight)
        self.apart_by = np.ascontiguousarray(v.apart_by, np.int64)
        self.V = int(self.D.shape[0] - (np.asarray(v.floor) > 0).sum())
        p = params
        self.prm = (p.epsilon, p.eta, p.s_min, p.s_max, p.k, p.c, p.beta, p.w_s2, p.w_s1, p.w_default, p.lam)

    def build(self, p_wrist: np.ndarray, q_ref: np.ndarray) -> Targets:
        B, n = p_wrist.shape[0], self.D.shape[0]
        target, direction = np.zeros((B, n, 3)), np.zeros((B, n, 3))
        weight, angle_weight, distance = np.zeros((B, n)), np.zeros((B, n)), np.zeros((B, n))
        s1, s2 = np.zeros((B, n), bool), np.zeros((B, n), bool)
        _targets(np.ascontiguousarray(p_wrist, dtype=np.float64), self.D, self.R, self.is_s1, self.is_s2,
                 self.s2_fingers, self.factor, self.floor_weight, self.apart_by, self.V, self.prm, target, weight,
                 angle_weight, direction, distance, s1, s2)  # fmt: skip
        return Targets(target=target, weight=weight, angle_weight=angle_weight, direction=direction, q_ref=q_ref,
                       human_distance=distance, s1_active=s1, s2_active=s2)  # fmt: skip
