"""The objective's value, exact gradient, exact Hessian and Gauss–Newton matrix, checked against finite
differences, torch autograd and a numpy re-implementation of the formula."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch
from torch.autograd.functional import hessian

from handretarget.objective.cost import VectorObjective
from handretarget.objective.targets import build_targets
from handretarget.robot.kinematics import forward_points

# Frames of the synthetic fixture: open hand, fist, mid-pinch (thumb–index s1 active), a wave.
FRAMES = [("open_close", 0), ("open_close", 60), ("pinch", 58), ("pinch", 45), ("wave", 30)]
PARAMS = {
    "config": {},
    "bare_angle": {"angle_smoothing": 0.0},
    "strong_angle_and_gamma": {"lam": 0.05, "gamma": 0.01, "angle_smoothing": 0.05},
}


def random_q(model, n: int, seed: int) -> torch.Tensor:
    u = torch.rand(n, model.n_joints, generator=torch.Generator().manual_seed(seed), dtype=torch.float64)
    return model.lower + u * (model.upper - model.lower)


def make_problem(retargeter, synthetic_sequences, batch: int, seed: int, **overrides):
    """(objective, q (B, N), targets) at random in-limit q, with real keypoints and a random q_ref."""
    params = retargeter.config.objective.model_copy(update=overrides)
    objective = VectorObjective(retargeter.model, retargeter.vectors, params)
    rng = np.random.default_rng(seed)
    picks = [FRAMES[i] for i in rng.integers(0, len(FRAMES), batch)]
    p_wrist_kp = torch.tensor(np.stack([synthetic_sequences[k][t] for k, t in picks]))
    q_ref = random_q(retargeter.model, batch, seed + 100)
    targets = build_targets(p_wrist_kp, retargeter.vectors, params, q_ref)
    return objective, random_q(retargeter.model, batch, seed), targets


@pytest.fixture(scope="module")
def paper_retargeter(load_retargeter):
    """The paper's objective (every weight the code default): its pinch closes, its in-pinch weight is 200."""
    return load_retargeter("allegro_right_pinch")


@pytest.fixture(scope="module")
def pinch_problem(paper_retargeter, synthetic_sequences):
    """Every frame of the batch holds an active s1 vector, so its weight-200 term is exercised."""
    objective, q, _ = make_problem(paper_retargeter, synthetic_sequences, 3, seed=11)
    p_wrist_kp = torch.tensor(synthetic_sequences["pinch"][[56, 58, 61]])
    targets = build_targets(p_wrist_kp, paper_retargeter.vectors, objective.params, torch.zeros_like(q))
    assert targets.s1_active.any(-1).all()
    return objective, q, targets


@pytest.mark.parametrize("batch", [1, 4, 9])
def test_cost_equals_derivatives_cost(right_retargeter, synthetic_sequences, batch: int) -> None:
    objective, q, targets = make_problem(right_retargeter, synthetic_sequences, batch, seed=batch)
    cost = objective.cost(q, targets)
    assert cost.shape == (batch,) and bool((cost > 1e-4).all())
    torch.testing.assert_close(objective.derivatives(q, targets)[0], cost, rtol=1e-14, atol=0.0)


@pytest.mark.parametrize("params", PARAMS.values(), ids=PARAMS.keys())
@pytest.mark.parametrize("batch", [1, 4])
def test_gradient_matches_finite_differences_and_autograd(
    right_retargeter, synthetic_sequences, batch: int, params: dict
) -> None:
    objective, q, targets = make_problem(right_retargeter, synthetic_sequences, batch, seed=20 + batch, **params)
    _, grad, _, _ = objective.derivatives(q, targets)
    h = 1e-6
    grad_fd = torch.zeros_like(q)
    for j in range(q.shape[1]):
        dq = torch.zeros_like(q)
        dq[:, j] = h
        grad_fd[:, j] = (objective.cost(q + dq, targets) - objective.cost(q - dq, targets)) / (2 * h)
    q_var = q.clone().requires_grad_(True)
    (grad_ad,) = torch.autograd.grad(objective.cost(q_var, targets).sum(), q_var)
    norm = grad.norm(dim=-1)
    assert bool((norm > 1e-3).all())
    rel_fd = ((grad - grad_fd).norm(dim=-1) / norm).max().item()
    rel_ad = ((grad - grad_ad).norm(dim=-1) / norm).max().item()
    assert rel_fd < 1e-6, f"gradient vs central differences: relative error {rel_fd:.2e}"
    assert rel_ad < 1e-6, f"gradient vs autograd: relative error {rel_ad:.2e}"


def autograd_hessians(objective, q: torch.Tensor, targets) -> torch.Tensor:
    """(B, N, N): frames are independent, so the Hessian of the summed cost is block-diagonal."""
    full = hessian(lambda z: objective.cost(z, targets).sum(), q)  # (B, N, B, N)
    b = torch.arange(q.shape[0])
    return full[b, :, b, :]


@pytest.mark.parametrize("params", PARAMS.values(), ids=PARAMS.keys())
@pytest.mark.parametrize("batch", [1, 3, 6])
def test_hessian_matches_autograd(right_retargeter, synthetic_sequences, batch: int, params: dict) -> None:
    objective, q, targets = make_problem(right_retargeter, synthetic_sequences, batch, seed=40 + batch, **params)
    _, _, H, _ = objective.derivatives(q, targets)
    H_ad = autograd_hessians(objective, q, targets)
    error = (H - H_ad).abs().max().item()
    assert error < 1e-8, f"H vs autograd: max abs error {error:.2e} (scale {H_ad.abs().max().item():.2e})"
    torch.testing.assert_close(H, H.transpose(1, 2), rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("where", ["random_q", "solution", "solution_angle_on_pinch"])
def test_hessian_with_active_pinch(paper_retargeter, synthetic_sequences, pinch_problem, where: str) -> None:
    objective, q, targets = pinch_problem
    if where != "random_q":  # the robot's pinch vectors are ~1 mm long here
        q = torch.tensor(paper_retargeter.retarget_batch(synthetic_sequences["pinch"][[56, 58, 61]]).qpos)
    if where == "solution_angle_on_pinch":  # keep λ on the pinch: the angle's curvature λ/‖r‖² is then extreme
        targets = replace(targets, angle_weight=torch.full_like(targets.weight, objective.params.lam))
    _, _, H, _ = objective.derivatives(q, targets)
    H_ad = autograd_hessians(objective, q, targets)
    error = (H - H_ad).abs().max().item()
    assert H_ad.abs().max().item() > (10.0 if where == "solution_angle_on_pinch" else 1.0)  # measured 27 vs 4.6
    assert error < 1e-8, f"H vs autograd (pinch): max abs error {error:.2e}, scale {H_ad.abs().max().item():.1e}"


@pytest.mark.parametrize("params", PARAMS.values(), ids=PARAMS.keys())
def test_gauss_newton_matrix_is_psd(right_retargeter, synthetic_sequences, pinch_problem, params: dict) -> None:
    objective, q, targets = make_problem(right_retargeter, synthetic_sequences, 16, seed=60, **params)
    min_eig_H = []
    for obj, q_, t_ in ((objective, q, targets), pinch_problem):
        _, _, H, G = obj.derivatives(q_, t_)
        torch.testing.assert_close(G, G.transpose(1, 2), rtol=0.0, atol=1e-12)
        assert torch.linalg.eigvalsh(G).min().item() >= -1e-12
        min_eig_H.append(torch.linalg.eigvalsh(H).min().item())
    # far from a minimum the exact Hessian is indefinite somewhere, which is why G exists at all
    assert min(min_eig_H) < 0.0


def test_gauss_newton_equals_hessian_at_zero_residual_without_angle(right_retargeter) -> None:
    """With λ = 0 and targets exactly the robot's vectors, the second-order kinematic term vanishes: H = G."""
    params = right_retargeter.config.objective.model_copy(update={"lam": 0.0})
    objective = VectorObjective(right_retargeter.model, right_retargeter.vectors, params)
    q = random_q(right_retargeter.model, 4, seed=70)
    r = objective.robot_vectors(q)
    d = r.norm(dim=-1)
    targets = build_targets(torch.zeros(4, 21, 3, dtype=torch.float64), right_retargeter.vectors, params, q)
    targets = replace(targets, target=r, direction=r / d.unsqueeze(-1))
    cost, grad, H, G = objective.derivatives(q, targets)
    assert cost.abs().max().item() < 1e-28 and grad.abs().max().item() < 1e-14
    torch.testing.assert_close(H, G, rtol=0.0, atol=1e-12)
    # ... and it is not so by accident: away from the targets they differ
    _, _, H_off, G_off = objective.derivatives(q + 0.2, targets)
    assert (H_off - G_off).abs().max().item() > 1e-4


@pytest.mark.parametrize("delta", [0.0, 0.02])
def test_cost_formula_by_hand(right_retargeter, synthetic_sequences, delta: float) -> None:
    objective, q, targets = make_problem(
        right_retargeter, synthetic_sequences, 5, seed=80, angle_smoothing=delta, lam=0.01, gamma=0.001
    )
    p = objective.params
    points, _, _ = forward_points(objective.model, q, jacobian=False)
    D = objective.vectors.D_robot.numpy()
    r = np.einsum("vp,bpk->bvk", D, points.numpy())
    t, w, v = targets.target.numpy(), targets.weight.numpy(), targets.direction.numpy()
    cos = np.einsum("bvk,bvk->bv", r, v) / np.linalg.norm(r, axis=-1)
    theta = np.arccos(np.clip(cos, -1.0, 1.0))
    theta_s = np.sqrt(theta**2 + delta**2) - delta
    floor = objective.vectors.floor.numpy()
    apart = floor > 0  # keep-apart rows: w·max(0, floor − ‖r‖)², no target, no angle
    factor = objective.vectors.factor.numpy()  # the config's per-vector weight, on distance and angle alike
    lam = np.where((targets.s1_active | targets.s2_active).numpy() | apart, 0.0, p.lam * factor)  # none on a pinch
    dq = q.numpy() - targets.q_ref.numpy()
    distance = (np.where(apart, 0.0, w) * ((r - t) ** 2).sum(-1)).sum(-1)
    keep_apart = (np.where(apart, w, 0.0) * np.maximum(floor - np.linalg.norm(r, axis=-1), 0.0) ** 2).sum(-1)
    expected = distance + (lam * theta_s).sum(-1) + p.gamma * (dq**2).sum(-1) + keep_apart
    np.testing.assert_allclose(objective.cost(q, targets).numpy(), expected, rtol=1e-12)
    assert ((lam * theta_s).sum(-1) > 1e-3 * expected).all()  # the angle part is large enough to matter
    assert targets.s1_active.any()  # and a pinch frame is among them


def test_keep_apart_rows_are_active_and_their_derivatives_exact(right_retargeter, synthetic_sequences) -> None:
    """At random postures fingers overlap: the keep-apart term is on, and gradient and Hessian stay exact."""
    objective, q, targets = make_problem(right_retargeter, synthetic_sequences, 200, seed=90)
    points, _, _ = forward_points(objective.model, q, jacobian=False)
    n = (objective.vectors.D_robot @ points).norm(dim=-1)
    floor = objective.vectors.floor
    inside = ((floor > 0) & (n < floor) & (targets.weight > 0)).any(-1)
    assert inside.sum() >= 6  # measured: 73 of 200 random postures have a pair closer than its floor
    pick = torch.nonzero(inside)[:6, 0]
    q, targets = q[pick], type(targets)(*(getattr(targets, f)[pick] for f in targets.__dataclass_fields__))
    cost, grad, H, G = objective.derivatives(q, targets)
    q_var = q.clone().requires_grad_(True)
    (grad_ad,) = torch.autograd.grad(objective.cost(q_var, targets).sum(), q_var)
    torch.testing.assert_close(grad, grad_ad, rtol=1e-9, atol=1e-12)
    assert (H - autograd_hessians(objective, q, targets)).abs().max().item() < 1e-8
    assert torch.linalg.eigvalsh(G).min().item() >= -1e-12
    no_apart = replace(targets, weight=torch.where(floor > 0, 0.0, targets.weight))
    assert (cost - objective.cost(q, no_apart) > 0).all()  # the term adds cost where pairs overlap
