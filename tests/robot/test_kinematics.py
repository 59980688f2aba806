"""Analytic FK, point Jacobians and joint axes against pytorch-kinematics, finite differences and a hand-made
URDF whose kinematics can be written down by hand."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import pytorch_kinematics as pk
import torch

from handretarget.errors import ConfigError
from handretarget.robot.kinematics import forward_points
from handretarget.robot.urdf import load_kinematic_model

REPO_ROOT = Path(__file__).resolve().parents[2]
URDF = REPO_ROOT / "urdf" / "allegro_hand_right.urdf"
JOINT_NAMES = [f"joint_{i}.0" for i in range(16)]
LINKS = ["wrist", "palm", *(f"link_{i}.0" for i in range(16)), *(f"link_{i}.0_tip" for i in (3, 7, 11, 15))]
N_CONFIGS = 200
PK_TOLERANCE_M = 1e-6  # pytorch-kinematics parses the URDF origins in float32


@pytest.fixture(scope="module")
def model():
    return load_kinematic_model(URDF, JOINT_NAMES, "wrist", LINKS)


def random_q(model, n: int, seed: int) -> torch.Tensor:
    u = torch.rand(n, model.n_joints, generator=torch.Generator().manual_seed(seed), dtype=torch.float64)
    return model.lower + u * (model.upper - model.lower)


def test_fk_matches_pytorch_kinematics(model) -> None:
    chain = pk.build_chain_from_urdf(URDF.read_bytes()).to(dtype=torch.float64)
    assert chain.get_joint_parameter_names() == JOINT_NAMES  # so q columns mean the same joints
    q = random_q(model, N_CONFIGS, seed=0)
    fk = chain.forward_kinematics(q)
    T_root_wrist = fk["wrist"].get_matrix()  # (B, 4, 4)
    T_wrist_root = torch.linalg.inv(T_root_wrist)
    p_wrist_pk = torch.stack([(T_wrist_root @ fk[link].get_matrix())[:, :3, 3] for link in LINKS], dim=1)  # (B, P, 3)
    p_wrist_points, _, _ = forward_points(model, q, jacobian=False)
    error = (p_wrist_points - p_wrist_pk).norm(dim=-1).max().item()
    print(f"analytic vs pytorch-kinematics FK: max error {error:.2e} m over {N_CONFIGS} configs")
    assert error < PK_TOLERANCE_M
    # The fingertips really move with q (a constant FK would pass the comparison only if pk were wrong too).
    assert p_wrist_points[:, LINKS.index("link_3.0_tip")].std(0).max() > 0.01


def test_axes_match_pytorch_kinematics(model) -> None:
    chain = pk.build_chain_from_urdf(URDF.read_bytes()).to(dtype=torch.float64)
    q = random_q(model, 20, seed=1)
    fk = chain.forward_kinematics(q)
    T_wrist_root = torch.linalg.inv(fk["wrist"].get_matrix())
    expected = []
    for i in range(16):
        frame = chain.find_frame(f"link_{i}.0")  # each joint_i.0 moves link_i.0; its axis is fixed in that link
        R_wrist_link = (T_wrist_root @ fk[f"link_{i}.0"].get_matrix())[:, :3, :3]
        expected.append(R_wrist_link @ frame.joint.axis)
    _, _, axes = forward_points(model, q)
    np.testing.assert_allclose(axes.numpy(), torch.stack(expected, 1).numpy(), atol=1e-6)
    np.testing.assert_allclose(axes.norm(dim=-1).numpy(), 1.0, atol=1e-12)


@pytest.mark.parametrize("batch", [1, 5])
def test_jacobian_matches_central_differences(model, batch: int) -> None:
    q = random_q(model, batch, seed=2 + batch)
    _, J, _ = forward_points(model, q)  # (B, P, 3, N)
    h = 1e-6
    J_fd = torch.zeros_like(J)
    for j in range(model.n_joints):
        dq = torch.zeros_like(q)
        dq[:, j] = h
        p_plus, _, _ = forward_points(model, q + dq, jacobian=False)
        p_minus, _, _ = forward_points(model, q - dq, jacobian=False)
        J_fd[..., j] = (p_plus - p_minus) / (2 * h)
    error = (J - J_fd).abs().max().item()
    assert error < 1e-7, f"Jacobian vs central differences: {error:.2e}"
    assert J.abs().max().item() > 0.05  # not vacuously zero


def test_batched_fk_equals_one_at_a_time(model) -> None:
    q = random_q(model, 4, seed=7)
    p_batch, J_batch, axes_batch = forward_points(model, q)
    for b in range(4):
        p, J, axes = forward_points(model, q[b : b + 1])
        torch.testing.assert_close(p[0], p_batch[b], rtol=0, atol=1e-15)
        torch.testing.assert_close(J[0], J_batch[b], rtol=0, atol=1e-15)
        torch.testing.assert_close(axes[0], axes_batch[b], rtol=0, atol=1e-15)


# -- a hand-made robot -------------------------------------------------------------------------------------
# base ─(fixed, +0.1 z, yaw 90°)→ wrist;  base ─(revolute j1 about z, at x = 0.1)→ link1
# ─(prismatic j2 along the link1 x axis, at x = 0.2)→ link2 ─(fixed, y = 0.05)→ tip
TWO_JOINT_URDF = """<?xml version="1.0"?>
<robot name="two_joint">
  <link name="base"/> <link name="wrist"/> <link name="link1"/> <link name="link2"/> <link name="tip"/>
  <joint name="wrist_joint" type="fixed">
    <parent link="base"/> <child link="wrist"/> <origin xyz="0 0 0.1" rpy="0 0 1.5707963267948966"/>
  </joint>
  <joint name="j1" type="revolute">
    <parent link="base"/> <child link="link1"/> <origin xyz="0.1 0 0"/> <axis xyz="0 0 2"/>
    <limit lower="-1.5" upper="1.2" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="prismatic">
    <parent link="link1"/> <child link="link2"/> <origin xyz="0.2 0 0"/> <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.05" effort="1" velocity="1"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/> <child link="tip"/> <origin xyz="0 0.05 0"/>
  </joint>
</robot>
"""


@pytest.fixture
def two_joint_urdf(tmp_path: Path) -> Path:
    path = tmp_path / "two_joint.urdf"
    path.write_text(TWO_JOINT_URDF)
    return path


def test_two_joint_robot_by_hand(two_joint_urdf: Path) -> None:
    # qpos order deliberately differs from the tree order: [j2 (prismatic), j1 (revolute)].
    model = load_kinematic_model(two_joint_urdf, ["j2", "j1"], "wrist", ["tip", "link1", "wrist"])
    np.testing.assert_array_equal(model.lower.numpy(), [0.0, -1.5])
    np.testing.assert_array_equal(model.upper.numpy(), [0.05, 1.2])
    rng = np.random.default_rng(0)
    q = np.stack([rng.uniform(0, 0.05, 6), rng.uniform(-1.5, 1.2, 6)], -1)  # (6, 2) = [d, theta]
    p, J, axes = forward_points(model, torch.tensor(q))
    d, th = q[:, 0], q[:, 1]
    c, s = np.cos(th), np.sin(th)
    # tip in base: (0.1, 0, 0) + Rz(θ)·(0.2 + d, 0.05, 0); wrist frame = Rz(−90°)·(p_base − (0, 0, 0.1))
    x_b, y_b = 0.1 + (0.2 + d) * c - 0.05 * s, (0.2 + d) * s + 0.05 * c
    p_wrist_tip = np.stack([y_b, -x_b, np.full_like(d, -0.1)], -1)
    np.testing.assert_allclose(p[:, 0].numpy(), p_wrist_tip, atol=1e-15)
    np.testing.assert_allclose(p[:, 1].numpy(), np.broadcast_to([0.0, -0.1, -0.1], (6, 3)), atol=1e-15)
    np.testing.assert_allclose(p[:, 2].numpy(), 0.0, atol=1e-15)
    # ∂tip/∂d = Rz(θ)·x, ∂tip/∂θ = z × (tip − joint), both rotated into the wrist frame
    dx_dd, dy_dd = c, s
    dx_dth, dy_dth = -(0.2 + d) * s - 0.05 * c, (0.2 + d) * c - 0.05 * s
    J_expected = np.zeros((6, 3, 2))
    J_expected[:, 0, 0], J_expected[:, 1, 0] = dy_dd, -dx_dd
    J_expected[:, 0, 1], J_expected[:, 1, 1] = dy_dth, -dx_dth
    np.testing.assert_allclose(J[:, 0].numpy(), J_expected, atol=1e-15)
    np.testing.assert_array_equal(J[:, 1:].numpy(), 0.0)  # link1 sits on the j1 axis; the wrist never moves
    # axes (qpos order): j2 = Rz(θ)·x in the wrist frame, j1 = z (the URDF's "0 0 2" normalised)
    np.testing.assert_allclose(axes[:, 0].numpy(), np.stack([s, -c, np.zeros(6)], -1), atol=1e-15)
    np.testing.assert_allclose(axes[:, 1].numpy(), np.broadcast_to([0.0, 0.0, 1.0], (6, 3)), atol=1e-15)


def test_unlisted_joint_is_held_at_zero(two_joint_urdf: Path) -> None:
    model = load_kinematic_model(two_joint_urdf, ["j1"], "wrist", ["tip"])
    th = 0.7
    p, J, _ = forward_points(model, torch.tensor([[th]], dtype=torch.float64))
    x_b, y_b = 0.1 + 0.2 * math.cos(th) - 0.05 * math.sin(th), 0.2 * math.sin(th) + 0.05 * math.cos(th)
    np.testing.assert_allclose(p[0, 0].numpy(), [y_b, -x_b, -0.1], atol=1e-15)
    assert J.shape == (1, 1, 3, 1)


@pytest.mark.parametrize(
    ("joints", "wrist", "links", "match"),
    [
        (["j1", "j2"], "wrist", ["tip", "finger"], r"link 'finger' is not in .*links: \['base', 'link1'"),
        (["j1", "j3"], "wrist", ["tip"], r"\['j3'\] are not movable joints .*it has \['j1', 'j2'\]"),
        (["j1", "j2"], "hand", ["tip"], r"link 'hand' is not in"),
        (["j1", "j2"], "link2", ["tip"], r"wrist_link 'link2' moves with joint 'j2'"),
    ],
)
def test_config_errors_name_the_problem(two_joint_urdf: Path, joints, wrist, links, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        load_kinematic_model(two_joint_urdf, joints, wrist, links)


def test_missing_urdf_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such file"):
        load_kinematic_model(tmp_path / "absent.urdf", ["j1"], "wrist", ["tip"])


def test_a_floating_root_and_a_continuous_joint(tmp_path: Path, two_joint_urdf: Path) -> None:
    """A URDF whose hand hangs off a world link by a floating joint is the same hand in its wrist frame; a
    continuous joint gets one turn, [−π, π]."""
    text = TWO_JOINT_URDF.replace('<link name="base"/>', '<link name="world"/> <link name="base"/>').replace(
        '<joint name="wrist_joint"', '<joint name="float" type="floating"><parent link="world"/>'
        '<child link="base"/><origin xyz="1 2 3" rpy="0.3 0 0"/></joint>\n  <joint name="wrist_joint"', 1
    ).replace('name="j1" type="revolute"', 'name="j1" type="continuous"')  # fmt: skip
    (tmp_path / "floating.urdf").write_text(text)
    floating = load_kinematic_model(tmp_path / "floating.urdf", ["j2", "j1"], "wrist", ["tip"])
    fixed = load_kinematic_model(two_joint_urdf, ["j2", "j1"], "wrist", ["tip"])
    np.testing.assert_allclose(floating.lower.numpy(), [0.0, -np.pi])
    np.testing.assert_allclose(floating.upper.numpy(), [0.05, np.pi])
    q = torch.tensor([[0.01, 2.5], [0.04, -3.0]], dtype=torch.float64)
    torch.testing.assert_close(forward_points(floating, q)[1], forward_points(fixed, q)[1], rtol=0, atol=1e-14)
    torch.testing.assert_close(forward_points(floating, q)[0], forward_points(fixed, q)[0], rtol=0, atol=1e-14)
