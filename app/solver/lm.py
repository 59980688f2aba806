"""Batched projected Levenberg–Marquardt with box constraints.

Every frame of the batch runs its own damping and its own accept/reject decision, all in tensor ops; a frame
that has converged is frozen while the rest go on. Iterates are clipped into the box, and joints pinned at a
bound with the gradient pushing outward are held out of the step (a projected Newton active set), so the
joint limits hold at every iterate, not only at the end.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch

from handretarget.solver.params import SolverParams

Evaluate = Callable[[torch.Tensor], tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]]


@dataclass(frozen=True)
class SolveResult:
    q: torch.Tensor  # (B, N) within [lower, upper]
    cost: torch.Tensor  # (B,)
    iterations: torch.Tensor  # (B,) long: accepted or rejected steps taken
    converged: torch.Tensor  # (B,) bool: a stopping test held before max_iters
    finite: torch.Tensor  # (B,) bool: False if the cost was ever NaN/inf at the start (bad targets)


def solve(
    evaluate: Evaluate,
    q0: torch.Tensor,
    lower: torch.Tensor,
    upper: torch.Tensor,
    params: SolverParams,
    max_iters: int,
) -> SolveResult:
    """Minimise ``evaluate``'s cost from q0 (B, N).

    ``evaluate(q)`` → (cost (B,), grad (B, N), H (B, N, N), G (B, N, N)): H is the Newton matrix and may be
    indefinite far from a minimum; G ⪰ 0 (Gauss–Newton) is used where H + μ·diag(G) has no Cholesky factor,
    so each iteration takes a Newton step where it can and a Gauss–Newton step elsewhere.
    """
    q = torch.minimum(torch.maximum(q0, lower), upper)
    cost, grad, H, G = evaluate(q)
    B, N = q.shape
    finite = torch.isfinite(cost)
    mu = torch.full((B,), params.mu0, dtype=q.dtype, device=q.device)
    converged = ~finite
    iterations = torch.zeros(B, dtype=torch.long, device=q.device)
    bound_tol = 1e-12
    for _ in range(max_iters):
        active = ~converged
        iterations = iterations + active
        pinned = ((q <= lower + bound_tol) & (grad > 0)) | ((q >= upper - bound_tol) & (grad < 0))
        free = (~pinned).to(q.dtype)
        g_free = grad * free
        # free joints: H + μ·diag(G) (Marquardt); pinned joints: identity rows, and a zero step
        damping = torch.diag_embed(mu.unsqueeze(-1) * (G.diagonal(dim1=1, dim2=2) + 1e-9) * free + (1.0 - free))
        mask = free.unsqueeze(-1) * free.unsqueeze(-2)
        L, info = torch.linalg.cholesky_ex(H * mask + damping)
        newton_failed = info != 0
        if bool(newton_failed.any()):
            L_gn, info_gn = torch.linalg.cholesky_ex(G * mask + damping)
            L = torch.where(newton_failed[:, None, None], L_gn, L)
            info = torch.where(newton_failed, info_gn, info)
        step = -torch.cholesky_solve(g_free.unsqueeze(-1), L).squeeze(-1)
        q_new = torch.minimum(torch.maximum(q + step, lower), upper)
        cost_new, grad_new, H_new, G_new = evaluate(q_new)
        accept = active & (info == 0) & torch.isfinite(cost_new) & (cost_new < cost)
        moved = (q_new - q).abs().amax(-1)
        drop = cost - cost_new
        small = active & ((moved <= params.xtol) | (accept & (drop <= params.ftol * cost.abs())))
        a = accept.unsqueeze(-1)
        q = torch.where(a, q_new, q)
        grad = torch.where(a, grad_new, grad)
        H = torch.where(a.unsqueeze(-1), H_new, H)
        G = torch.where(a.unsqueeze(-1), G_new, G)
        cost = torch.where(accept, cost_new, cost)
        mu = torch.where(accept, mu * 0.3, mu * 10.0).clamp(1e-12, params.mu_max)
        stationary = g_free.abs().amax(-1) <= params.gtol
        saturated = active & ~accept & (mu >= params.mu_max)  # no descent step left at any damping
        converged = converged | small | (active & stationary) | saturated
        if bool(converged.all()):
            break
    return SolveResult(q=q, cost=cost, iterations=iterations, converged=converged & finite, finite=finite)
