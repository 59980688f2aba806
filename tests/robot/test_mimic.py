"""Mimic joints move with the joint they follow — in the forward kinematics, their exact derivatives, the
compiled kernels and the solve — on the project's coupled Allegro (urdf/allegro_hand_right_coupled.urdf: each
finger's DIP = 0.8·PIP + 0.05 rad)."""

from __future__ import annotations

from dataclasses import fields, replace
from pathlib import Path

import numpy as np
import pytest
import torch
from torch.autograd.functional import hessian, jacobian

from handretarget.errors import ConfigError
from handretarget.robot.kinematics import forward_points
from handretarget.robot.urdf import full_joint_values, load_kinematic_model, mimic_couplings, read_urdf
from handretarget.solver.compiled import FrameTargets, _evaluate, pack

URDF_DIR = Path(__file__).resolve().parents[2] / "urdf"
FULL_URDF = URDF_DIR / "allegro_hand_right.urdf"
COUPLED_URDF = URDF_DIR / "allegro_hand_right_coupled.urdf"
ALL = [f"joint_{i}.0" for i in range(16)]
DRIVEN = [j for j in ALL if j not in ("joint_3.0", "joint_7.0", "joint_11.0")]
LINKS = [f"link_{i}.0" for i in range(16)] + [f"link_{i}.0_tip" for i in (3, 7, 11, 15)]


@pytest.fixture(scope="module")
def coupled():
    return load_kinematic_model(COUPLED_URDF, DRIVEN, "wrist", LINKS)


def random_q(model, n: int, seed: int) -> torch.Tensor:
    u = torch.rand(n, model.n_joints, generator=torch.Generator().manual_seed(seed), dtype=torch.float64)
    return model.lower + u * (model.upper - model.lower)


def test_couplings_are_read_from_the_urdf() -> None:
    couplings = mimic_couplings(read_urdf(COUPLED_URDF)[2], DRIVEN)
    assert [(c.joint, c.driver, c.mult, c.offset) for c in couplings] == [
        ("joint_3.0", "joint_2.0", 0.8, 0.05), ("joint_7.0", "joint_6.0", 0.8, 0.05),
        ("joint_11.0", "joint_10.0", 0.8, 0.05),
    ]  # fmt: skip
    names, values = full_joint_values(couplings, DRIVEN, np.arange(13.0))
    assert names[13:] == ["joint_3.0", "joint_7.0", "joint_11.0"]
    np.testing.assert_allclose(values[13:], [0.8 * 2 + 0.05, 0.8 * 5 + 0.05, 0.8 * 8 + 0.05])


def test_coupled_fk_is_the_full_hand_at_the_followed_angles(coupled) -> None:
    full = load_kinematic_model(FULL_URDF, ALL, "wrist", LINKS)
    q = random_q(coupled, 6, seed=1)
    names, values = full_joint_values(mimic_couplings(read_urdf(COUPLED_URDF)[2], DRIVEN), DRIVEN, q.numpy())
    q_full = torch.from_numpy(values[:, [names.index(j) for j in ALL]])
    p_coupled, _, _ = forward_points(coupled, q, jacobian=False)
    p_full, _, _ = forward_points(full, q_full, jacobian=False)
    np.testing.assert_allclose(p_coupled.numpy(), p_full.numpy(), atol=1e-14)
    # and the DIP does move: the coupled tips are not where a DIP held at 0 would put them
    q_held = q_full.clone()
    q_held[:, [3, 7, 11]] = 0.0
    assert (forward_points(full, q_held, jacobian=False)[0] - p_full).norm(dim=-1).max() > 0.01


def test_jacobian_matches_autograd(coupled) -> None:
    q = random_q(coupled, 3, seed=2)
    _, J, _ = forward_points(coupled, q)  # (B, P, 3, N)
    for b in range(3):
        J_ad = jacobian(lambda x: forward_points(coupled, x[None], jacobian=False)[0][0], q[b])  # (P, 3, N)
        np.testing.assert_allclose(J[b].numpy(), J_ad.numpy(), atol=1e-13)
    assert J[:, :, :, DRIVEN.index("joint_2.0")].abs().max() > 0.05


@pytest.fixture(scope="module")
def coupled_retargeter(load_retargeter):
    return load_retargeter("allegro_right_coupled", backend="torch")


def _targets(r, synthetic_sequences, n: int, seed: int):
    rng = np.random.default_rng(seed)
    kp = np.concatenate([synthetic_sequences[k] for k in ("open_close", "pinch", "wave")])
    p_wrist, _ = r.to_wrist_keypoints(kp[rng.choice(len(kp), n, replace=False)], frame="wrist", landmarks="world")
    p_wrist = torch.from_numpy(p_wrist)
    q_ref = random_q(r.model, n, seed + 1)
    return random_q(r.model, n, seed + 2), r.targets(p_wrist, q_ref)


def test_objective_gradient_and_hessian_match_autograd(coupled_retargeter, synthetic_sequences) -> None:
    r = coupled_retargeter
    q, targets = _targets(r, synthetic_sequences, 4, seed=5)
    _, grad, H, _ = r.objective.derivatives(q, targets)
    for b in range(4):
        one = replace(targets, **{f.name: getattr(targets, f.name)[b : b + 1] for f in fields(targets)})

        def cost(x, one=one):
            return r.objective.cost(x[None], one)[0]

        x = q[b].clone().requires_grad_(True)
        (g_ad,) = torch.autograd.grad(cost(x), x)
        H_ad = hessian(cost, q[b])
        np.testing.assert_allclose(grad[b].numpy(), g_ad.numpy(), rtol=1e-9, atol=1e-10)
        np.testing.assert_allclose(H[b].numpy(), H_ad.numpy(), rtol=1e-8, atol=1e-9)
    assert H.abs().max() > 1e-3


def test_compiled_derivatives_match_torch(coupled_retargeter, synthetic_sequences) -> None:
    r = coupled_retargeter
    q, targets = _targets(r, synthetic_sequences, 6, seed=9)
    cost, grad, H, G = r.objective.derivatives(q, targets)
    packed = pack(r.model, r.vectors)
    p = r.config.objective
    n = r.model.n_joints
    for b in range(len(q)):
        g, Hb, Gb = np.empty(n), np.empty((n, n)), np.empty((n, n))
        f = FrameTargets(*(np.ascontiguousarray(x[b].numpy()) for x in (
            targets.target, targets.weight, targets.direction, targets.q_ref, targets.angle_weight)))  # fmt: skip
        c = _evaluate(q[b].numpy(), packed, f, p.gamma, p.angle_smoothing, True, g, Hb, Gb)
        assert c == pytest.approx(float(cost[b]), rel=1e-12)
        np.testing.assert_allclose(g, grad[b].numpy(), atol=1e-12)
        np.testing.assert_allclose(Hb, H[b].numpy(), atol=1e-12)
        np.testing.assert_allclose(Gb, G[b].numpy(), atol=1e-12)


def test_coupled_hand_retargets_on_both_backends(load_retargeter, synthetic_sequences) -> None:
    kp = np.concatenate([synthetic_sequences[k][::6] for k in ("open_close", "pinch", "wave")])
    fast = load_retargeter("allegro_right_coupled", backend="compiled").retarget_batch(kp, frame="wrist")
    ref = load_retargeter("allegro_right_coupled", backend="torch").retarget_batch(kp, frame="wrist")
    assert fast.qpos.shape == (len(kp), 13) and np.isfinite(fast.qpos).all()
    assert fast.converged.mean() > 0.9
    assert np.abs(fast.qpos - ref.qpos).max() < 1e-6


def test_limits_narrow_so_a_follower_stays_within_its_own(tmp_path) -> None:
    # DIP = 2·PIP: the PIP may go no further than half the DIP's upper limit
    text = COUPLED_URDF.read_text().replace('multiplier="0.8" offset="0.05"', 'multiplier="2" offset="0"')
    (tmp_path / "hand.urdf").write_text(text)
    model = load_kinematic_model(tmp_path / "hand.urdf", DRIVEN, "wrist", LINKS)
    dip_upper = {j.name: j.upper for j in read_urdf(FULL_URDF)[2]}["joint_3.0"]
    assert model.upper[DRIVEN.index("joint_2.0")].item() == pytest.approx(dip_upper / 2)
    impossible = text.replace('multiplier="2" offset="0"', 'multiplier="1" offset="5"', 1)
    (tmp_path / "bad.urdf").write_text(impossible)
    with pytest.raises(ConfigError, match="no value of joint_2.0 keeps both joints within their limits"):
        load_kinematic_model(tmp_path / "bad.urdf", DRIVEN, "wrist", LINKS)


def test_a_mimic_cannot_be_driven_itself(tmp_path) -> None:
    with pytest.raises(ConfigError, match=r"\['joint_3.0'\] are not movable joints .* to drive"):
        load_kinematic_model(COUPLED_URDF, [*DRIVEN, "joint_3.0"], "wrist", LINKS)


def test_init_config_on_a_coupled_hand_drives_only_the_actuated_joints(tmp_path, synthetic_sequences) -> None:
    from handretarget.cli.main import main
    from handretarget.retarget.mappers import load_mapper

    out = tmp_path / "hand.yaml"
    assert main(["init-config", str(COUPLED_URDF), "-o", str(out)]) == 0
    m = load_mapper(out)
    assert list(m.config.joint_names) == DRIVEN and m.config.held == ()
    res = m.retarget_batch(synthetic_sequences["open_close"][::10], frame="wrist")
    assert res.converged.mean() > 0.9 and np.isfinite(res.qpos).all()


def test_the_check_moves_mimic_joints_with_their_joint(coupled) -> None:
    import pybullet as pb

    from handretarget.sim.hand import SimHand

    q = random_q(coupled, 1, seed=4)[0].numpy()
    names, values = full_joint_values(mimic_couplings(read_urdf(COUPLED_URDF)[2], DRIVEN), DRIVEN, q)
    tips = [f"link_{i}.0_tip" for i in (3, 7, 11, 15)]
    with SimHand(COUPLED_URDF, DRIVEN) as sim_coupled, SimHand(FULL_URDF, ALL) as sim_full:
        sim_coupled.reset(q)
        sim_full.reset(values[[names.index(j) for j in ALL]])
        for tip in tips:
            np.testing.assert_allclose(sim_coupled.link_position(tip), sim_full.link_position(tip), atol=1e-9)
        sim_coupled.reset(np.zeros(13))
        reached = sim_coupled.drive(q, 480)
        dip = sim_coupled.joint_index[0] + 3  # joint_3.0 follows joint_2.0
        assert pb.getJointInfo(sim_coupled.body, dip, physicsClientId=sim_coupled.client)[1] == b"joint_3.0"
        dip_angle = pb.getJointState(sim_coupled.body, dip, physicsClientId=sim_coupled.client)[0]
        assert dip_angle == pytest.approx(0.8 * reached[DRIVEN.index("joint_2.0")] + 0.05, abs=0.02)
