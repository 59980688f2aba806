"""The retargeting objective as a pure function of joint angles and targets, plus its derivatives.

C(q) = Σ_i [ w_i·‖r_i(q) − t_i‖² + λ_i·θ_δ(r_i(q), r*_i) ] + γ‖q − q_ref‖² + Σ_k w_k·max(0, m_k − ‖r_k(q)‖)²

(λ_i = λ, or 0 on an active pinch vector: see ``handretarget.objective.targets``; k runs over the config's keep-apart
pairs of robot points: rows of the same vector set with no human side and λ = 0, whose frame weight is w_k.)

``cost`` is the objective (autograd-friendly, used by tests and as the reference). ``derivatives`` returns
the same cost, its exact gradient, its exact Hessian H and a positive semi-definite Gauss–Newton matrix G.
The exact Hessian matters: the robot cannot copy a human hand, residuals stay centimetres large, and
Gauss–Newton alone then converges linearly. H is built from the joint axes and point Jacobians (second
derivatives of a revolute chain are cross products of its axes), so it costs a few batched ops.
"""

from __future__ import annotations

import torch

from handretarget.objective.params import ObjectiveParams
from handretarget.objective.targets import Targets, VectorSet
from handretarget.robot.kinematics import KinematicModel, forward_points, slot_kinematics

_TINY = 1e-12


class VectorObjective:
    """Robot model + target vectors + parameters; B frames, V vectors, N joints."""

    def __init__(self, model: KinematicModel, vectors: VectorSet[torch.Tensor], params: ObjectiveParams):
        self.model, self.vectors, self.params = model, vectors, params

    def robot_vectors(self, q: torch.Tensor) -> torch.Tensor:
        """q (B, N) → r (B, V, 3) metres, robot wrist frame."""
        return self.vectors.D_robot @ forward_points(self.model, q, jacobian=False)[0]

    def cost(self, q: torch.Tensor, targets: Targets[torch.Tensor]) -> torch.Tensor:
        """Exact objective, (B,)."""
        return self._cost_terms(self.robot_vectors(q), q, targets)[0]

    def derivatives(self, q: torch.Tensor, targets: Targets[torch.Tensor]):
        """(cost (B,), gradient (B, N), Newton matrix H (B, N, N), Gauss–Newton matrix G (B, N, N) ⪰ 0)."""
        p = self.params
        D = self.vectors.D_robot
        points, J_s, axes = slot_kinematics(self.model, q)  # per slot: mimic joints have their own
        J = self.model.to_columns(J_s)
        B, P, _, N = J.shape
        r = D @ points
        J_r = (D @ J.reshape(B, P, 3 * N)).reshape(B, -1, 3, N)  # (B, V, 3, N)
        V = J_r.shape[1]
        cost, e, u, cos_t, sin_t, theta, n_r = self._cost_terms(r, q, targets)
        lam = targets.angle_weight  # (B, V)
        # θ's frame: u along r, w in the (r, r*) plane toward r*, b = u × w; ∂θ/∂r = −w/‖r‖
        s_hat = sin_t.clamp_min(_TINY)
        w = (targets.direction - cos_t.unsqueeze(-1) * u) / s_hat.unsqueeze(-1)
        root = torch.sqrt(theta * theta + p.angle_smoothing**2).clamp_min(_TINY)
        a = theta / root  # dθ_δ/dθ
        g_theta_r = -(a / n_r).unsqueeze(-1) * w  # ∂θ_δ/∂r
        J_u = (u.unsqueeze(-1) * J_r).sum(2)  # (B, V, N): the Jacobian's component along u
        J_w = (w.unsqueeze(-1) * J_r).sum(2)
        J_b = (torch.linalg.cross(u, w, dim=-1).unsqueeze(-1) * J_r).sum(2)
        g_theta_q = -J_w / n_r.unsqueeze(-1)  # ∂θ/∂q, (B, V, N)
        w_plain, w_floor = self._split(targets.weight)
        we = w_plain.unsqueeze(-1) * e
        grad = 2.0 * (J_r * we.unsqueeze(-1)).sum((1, 2)) + ((lam * a).unsqueeze(-1) * g_theta_q).sum(1)
        grad = grad + 2.0 * p.gamma * (q - targets.q_ref)
        # keep-apart: w·(m − n)² on rows closer than m; ∂/∂r = −2w·gap·u, ∂²/∂r² = 2w[(1 + gap/n)uuᵀ − (gap/n)I]
        gap = (self.vectors.floor - n_r).clamp_min(0.0)  # (B, V), 0 on ordinary and far-apart rows
        w_gap = 2.0 * w_floor * gap
        grad = grad - (w_gap.unsqueeze(-1) * J_u).sum(1)

        rows_d = (torch.sqrt(2.0 * w_plain)[..., None, None] * J_r).reshape(B, 3 * V, N)
        H_d = rows_d.transpose(1, 2) @ rows_d
        # G: θ_δ ≤ its quadratic majoriser of curvature (dθ_δ/dθ)/θ = 1/root along ∇θ
        rows_a = torch.sqrt(lam / root).unsqueeze(-1) * g_theta_q
        active = (gap > 0).to(q.dtype)
        rows_f = torch.sqrt(2.0 * w_floor * active).unsqueeze(-1) * J_u  # (B, V, N)
        G = H_d + rows_a.transpose(1, 2) @ rows_a + rows_f.transpose(1, 2) @ rows_f
        G.diagonal(dim1=1, dim2=2).add_(2.0 * p.gamma)
        # ∇²θ_δ = a·∇²θ + (d²θ_δ/dθ²)·∇θ∇θᵀ,  ∂²θ/∂r² = (w uᵀ + u wᵀ + (cosθ/sinθ)·b bᵀ)/‖r‖²
        a_n2 = lam * a / (n_r * n_r)
        X = J_u.transpose(1, 2) @ (J_w * a_n2.unsqueeze(-1))
        theta_over_sin = torch.where(sin_t > 1e-6, theta / s_hat, torch.ones_like(theta))
        curv_b = lam * theta_over_sin * cos_t / (root * n_r * n_r)  # a·cosθ/(sinθ‖r‖²), finite at θ = 0
        curv_t = lam * p.angle_smoothing**2 / root**3
        H_theta = X + X.transpose(1, 2) + J_b.transpose(1, 2) @ (J_b * curv_b.unsqueeze(-1))
        H_theta = H_theta + g_theta_q.transpose(1, 2) @ (g_theta_q * curv_t.unsqueeze(-1))
        # second-order kinematics: Σ_P S_P·∂²p_P/∂θ_a∂θ_b = Σ_P S_P·(ω_a × J_P[:, b]) for slot a upstream of b,
        # S_P = Σ_v D[v, P]·∂C/∂r_v; then into qpos columns as (∂θ/∂q)ᵀ·K·(∂θ/∂q), θ linear in q
        S = D.T @ (2.0 * we + lam.unsqueeze(-1) * g_theta_r - w_gap.unsqueeze(-1) * u)  # (B, P, 3)
        J_t = J_s.transpose(2, 3)  # (B, P, S, 3)
        C = torch.linalg.cross(J_t, S.unsqueeze(2).expand_as(J_t), dim=-1).sum(1)  # (B, S, 3)
        upper = (axes @ C.transpose(1, 2)) * self.model.upstream
        kin = upper + upper.transpose(1, 2) - torch.diag_embed(upper.diagonal(dim1=1, dim2=2))
        kin = self.model.to_columns(self.model.to_columns(kin).transpose(1, 2))  # symmetric: Mᵀ·K·M
        ratio = gap / n_r
        H_f = rows_f.transpose(1, 2) @ (rows_f * (1.0 + ratio).unsqueeze(-1))
        rows_r = (torch.sqrt(w_gap / n_r)[..., None, None] * J_r).reshape(B, 3 * V, N)
        H_f = H_f - rows_r.transpose(1, 2) @ rows_r
        H = H_d + H_theta + H_f + kin
        H.diagonal(dim1=1, dim2=2).add_(2.0 * p.gamma)
        return cost, grad, H, G

    def _split(self, weight: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """A frame's weights (B, V) → (target vectors' weights, keep-apart rows' weights), each 0 elsewhere."""
        apart = self.vectors.floor > 0
        return torch.where(apart, 0.0, weight), torch.where(apart, weight, 0.0)

    def _cost_terms(self, r: torch.Tensor, q: torch.Tensor, targets: Targets[torch.Tensor]):
        p = self.params
        e = r - targets.target
        n_r = torch.linalg.vector_norm(r, dim=-1).clamp_min(_TINY)
        u = r / n_r.unsqueeze(-1)
        v = targets.direction
        cos_t = (u * v).sum(-1)
        x = torch.linalg.cross(u, v, dim=-1)
        # √(|x|² + tiny): the norm's gradient at x = 0 (a keep-apart row has no human direction, v = 0) is NaN,
        # and 0·NaN would poison the frame's autograd even with the row's angle weight at 0
        sin_t = torch.sqrt((x * x).sum(-1) + _TINY * _TINY)
        theta = torch.atan2(sin_t, cos_t)
        theta_s = torch.sqrt(theta * theta + p.angle_smoothing**2) - p.angle_smoothing
        dq = q - targets.q_ref
        w_plain, w_floor = self._split(targets.weight)
        gap = (self.vectors.floor - n_r).clamp_min(0.0)  # keep-apart rows closer than their floor
        cost = (
            (w_plain * (e * e).sum(-1)).sum(-1)
            + (targets.angle_weight * theta_s).sum(-1)
            + p.gamma * (dq * dq).sum(-1)
            + (w_floor * gap * gap).sum(-1)
        )
        return cost, e, u, cos_t, sin_t, theta, n_r
