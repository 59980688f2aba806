"""The batched projected LM on problems whose answer is known: box-constrained convex quadratics, a cost
that is NaN at the start, and a budget too small to converge."""

from __future__ import annotations

import torch

from handretarget.solver.lm import solve
from handretarget.solver.params import SolverParams

N = 6
B = 8
PARAMS = SolverParams()


def box_quadratic(seed: int):
    """B convex quadratics ½(q − c)ᵀA(q − c) on the box [−1, 1]ᴺ whose constrained minimiser q* is known.

    q* is drawn with some coordinates on a bound; c is then placed so that the gradient A(q* − c) is zero on
    the free coordinates and pushes outward on the bound ones (the KKT conditions, sufficient for a convex
    problem).
    """
    g = torch.Generator().manual_seed(seed)
    M = torch.randn(B, N, N, generator=g, dtype=torch.float64)
    A = M @ M.transpose(1, 2) + 0.5 * torch.eye(N, dtype=torch.float64)
    q_star = torch.rand(B, N, generator=g, dtype=torch.float64) * 1.6 - 0.8
    at_lower = torch.rand(B, N, generator=g) < 0.25
    at_upper = ~at_lower & (torch.rand(B, N, generator=g) < 0.25)
    at_lower[:, 0], at_upper[:, 1] = True, True  # every frame has both kinds of active bound
    q_star = torch.where(at_lower, -1.0, torch.where(at_upper, 1.0, q_star)).to(torch.float64)
    push = torch.rand(B, N, generator=g, dtype=torch.float64) + 0.5
    g_star = torch.where(at_lower, push, torch.where(at_upper, -push, torch.zeros_like(push)))
    c = q_star - torch.linalg.solve(A, g_star.unsqueeze(-1)).squeeze(-1)
    lower, upper = -torch.ones(N, dtype=torch.float64), torch.ones(N, dtype=torch.float64)
    return A, c, q_star, lower, upper


def quadratic_evaluate(A: torch.Tensor, c: torch.Tensor, seen: list | None = None):
    def evaluate(q: torch.Tensor):
        if seen is not None:
            seen.append(q.clone())
        e = (q - c).unsqueeze(-1)
        cost = 0.5 * (e.transpose(1, 2) @ A @ e).squeeze(-1).squeeze(-1)
        grad = (A @ e).squeeze(-1)
        return cost, grad, A.clone(), A.clone()

    return evaluate


def test_finds_known_box_constrained_minimiser() -> None:
    A, c, q_star, lower, upper = box_quadratic(seed=0)
    unconstrained_inside = ((c > lower) & (c < upper)).all(-1)
    assert not unconstrained_inside.any()  # the bounds really bind
    seen: list[torch.Tensor] = []
    q0 = torch.rand(B, N, generator=torch.Generator().manual_seed(1), dtype=torch.float64) * 2 - 1
    res = solve(quadratic_evaluate(A, c, seen), q0, lower, upper, PARAMS, max_iters=60)
    error = (res.q - q_star).abs().max().item()
    assert error < 1e-8, f"max |q − q*| = {error:.2e}"
    assert res.converged.all() and res.finite.all()
    assert (res.iterations < 60).all() and (res.iterations >= 1).all()
    # joint limits hold at every iterate the solver evaluated, not only at the end
    every_q = torch.cat(seen)
    assert (every_q >= lower).all() and (every_q <= upper).all()
    e = (res.q - c).unsqueeze(-1)
    torch.testing.assert_close(res.cost, 0.5 * (e.transpose(1, 2) @ A @ e).reshape(B), rtol=1e-14, atol=0.0)


def test_start_outside_box_is_clipped_first() -> None:
    A, c, q_star, lower, upper = box_quadratic(seed=2)
    seen: list[torch.Tensor] = []
    q0 = torch.full((B, N), 5.0, dtype=torch.float64)
    res = solve(quadratic_evaluate(A, c, seen), q0, lower, upper, PARAMS, max_iters=60)
    torch.testing.assert_close(seen[0], torch.ones(B, N, dtype=torch.float64), rtol=0.0, atol=0.0)
    assert (res.q - q_star).abs().max().item() < 1e-8 and res.converged.all()


def test_nan_cost_at_start_is_reported_and_q_stays_finite() -> None:
    A, c, q_star, lower, upper = box_quadratic(seed=3)
    good = quadratic_evaluate(A, c)
    bad_frame = 2

    def evaluate(q: torch.Tensor):
        cost, grad, H, G = good(q)
        cost, grad = cost.clone(), grad.clone()
        cost[bad_frame], grad[bad_frame] = float("nan"), float("nan")
        return cost, grad, H, G

    q0 = torch.zeros(B, N, dtype=torch.float64)
    res = solve(evaluate, q0, lower, upper, PARAMS, max_iters=30)
    assert torch.isfinite(res.q).all()
    assert res.finite.tolist() == [i != bad_frame for i in range(B)]
    assert res.converged.tolist() == [i != bad_frame for i in range(B)]
    torch.testing.assert_close(res.q[bad_frame], q0[bad_frame], rtol=0.0, atol=0.0)
    others = torch.arange(B) != bad_frame
    assert (res.q[others] - q_star[others]).abs().max().item() < 1e-8  # one bad frame does not spoil the rest


def test_one_iteration_from_far_is_not_claimed_converged() -> None:
    A, c, q_star, lower, upper = box_quadratic(seed=4)
    q0 = -q_star  # far: every bound coordinate starts on the opposite bound
    res = solve(quadratic_evaluate(A, c), q0, lower, upper, PARAMS, max_iters=1)
    assert not res.converged.any()
    assert res.iterations.tolist() == [1] * B
    assert (res.q - q_star).abs().amax(-1).min().item() > 1e-3  # indeed not there yet
    assert (res.q >= lower).all() and (res.q <= upper).all()


def test_converged_frames_are_frozen() -> None:
    """A frame that starts at its minimiser stops at once while the others go on; it must not drift."""
    A, c, q_star, lower, upper = box_quadratic(seed=5)
    q0 = torch.zeros(B, N, dtype=torch.float64)
    q0[0] = q_star[0]
    first = solve(quadratic_evaluate(A, c), q0, lower, upper, PARAMS, max_iters=1)
    res = solve(quadratic_evaluate(A, c), q0, lower, upper, PARAMS, max_iters=60)
    assert first.converged.tolist() == [True] + [False] * (B - 1)
    torch.testing.assert_close(res.q[0], first.q[0], rtol=0.0, atol=0.0)  # untouched after it converged
    assert (res.q[0] - q_star[0]).abs().max().item() < 1e-14
    assert res.iterations[0].item() == 1 and (res.iterations[1:] > 1).all()
