"""Pins the three-finger hand: the D-H product is the closed form, IK inverts FK on every branch and flags the
ones it cannot reach, and the URDF (generated, committed) is the same hand for our kinematics and PyBullet."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pybullet
import pytest
import torch

from handretarget.errors import InvalidInput
from handretarget.robot import three_finger as tf
from handretarget.robot.kinematics import forward_points
from handretarget.robot.urdf import load_kinematic_model, read_urdf_limits

REPO_ROOT = Path(__file__).resolve().parents[2]
URDF = REPO_ROOT / "urdf" / "three_finger_hand.urdf"
GENERATOR = REPO_ROOT / "urdf" / "make_three_finger.py"
JOINT_NAMES = [f"finger{k}_joint{i}" for k in (1, 2, 3) for i in (1, 2, 3)]
TIP_LINKS = [f"finger{k}_tip" for k in (1, 2, 3)]
N_ROUND_TRIP = 5000
DIMS = tf.DIMS
L1, L2, L3 = DIMS.l1, DIMS.l2, DIMS.l3
LOWER, UPPER = np.array(tf.LIMITS.lower), np.array(tf.LIMITS.upper)


def random_theta(shape: tuple[int, ...], seed: int, lower=LOWER, upper=UPPER) -> np.ndarray:
    return lower + (upper - lower) * np.random.default_rng(seed).random((*shape, 3))


def rot_z(t: float) -> np.ndarray:
    return np.array([[math.cos(t), -math.sin(t), 0.0], [math.sin(t), math.cos(t), 0.0], [0.0, 0.0, 1.0]])


def joint2(theta1: float) -> np.ndarray:
    """The flexion axis' position in the base frame."""
    return rot_z(theta1) @ np.array([L1, 0.0, 0.0])


def in_plane(theta1: float, angle: float, length: float) -> np.ndarray:
    """A vector in the finger plane at theta1, `angle` from the finger's rest direction toward the palm side."""
    return rot_z(theta1) @ np.array([length * math.cos(angle), 0.0, -length * math.sin(angle)])


# --- D-H geometry -----------------------------------------------------------------------------------------------


def test_dh_matrix_is_rotz_transz_transx_rotx() -> None:
    theta, alpha, a, d = 0.7, -0.4, 0.03, 0.02
    Rz, Rx, Tz, Tx = np.eye(4), np.eye(4), np.eye(4), np.eye(4)
    Rz[:3, :3] = rot_z(theta)
    Rx[1:3, 1:3] = [[math.cos(alpha), -math.sin(alpha)], [math.sin(alpha), math.cos(alpha)]]
    Tz[2, 3], Tx[0, 3] = d, a
    np.testing.assert_allclose(tf.dh_matrix(theta, alpha, a, d), Rz @ Tz @ Tx @ Rx, atol=1e-15)
    assert tf.dh_matrix(np.zeros((4, 5)), alpha, a, d).shape == (4, 5, 4, 4)


def test_dh_product_equals_closed_form() -> None:
    theta = np.random.default_rng(0).uniform(-math.pi, math.pi, (4000, 3))
    T = tf.finger_transform(theta)
    assert np.abs(T[:, :3, 3] - tf.fingertip(theta)).max() < 1e-12
    assert tf.finger_transform(theta.reshape(20, 200, 3)).shape == (20, 200, 4, 4)


def test_dh_table_as_printed_is_not_the_closed_form() -> None:
    """α = −90° on link 2, as printed, makes joints 1 and 2 parallel: the reason for DH_ALPHA_RAD."""
    theta = (0.3, 0.7, 0.5)
    A1 = tf.dh_matrix(theta[0], 0.0, L1, 0.0)
    T = A1 @ tf.dh_matrix(theta[1], -math.pi / 2, L2, 0.0) @ tf.dh_matrix(theta[2], 0.0, L3, 0.0)
    assert np.linalg.norm(T[:3, 3] - tf.fingertip(theta)) > 0.05
    np.testing.assert_allclose(A1[:3, 2], [0.0, 0.0, 1.0])  # joint 2's axis is joint 1's
    # The reading we use: joints 2 and 3 parallel to each other, perpendicular to joint 1.
    T_used = tf.dh_matrix(theta[0], tf.DH_ALPHA_RAD[0], L1, 0.0)
    assert abs(T_used[:3, 2] @ np.array([0.0, 0.0, 1.0])) < 1e-15


def test_flexion_closes_toward_palm_centre() -> None:
    """θ = 0 stands every finger on the palm along its normal; positive flexion moves each tip toward the
    palm's centre line, and the three tips can meet above the palm."""
    straight = tf.fingertips_palm(np.zeros((3, 3)))
    np.testing.assert_allclose(straight[:, 2], L1 + L2 + L3, atol=1e-15)
    np.testing.assert_allclose(np.hypot(straight[:, 0], straight[:, 1]), tf.BASE_RADIUS_M, atol=1e-15)
    assert straight[0, 0] < 0 < straight[1, 0] and straight[2, 1] < 0 < straight[1, 1]  # thumb at −x
    flexed = tf.fingertips_palm(np.tile([0.0, 0.3, 0.3], (3, 1)))
    assert np.all(np.hypot(flexed[:, 0], flexed[:, 1]) < tf.BASE_RADIUS_M - 0.02)
    meet = tf.inverse_palm(np.tile([0.0, 0.0, 0.07], (3, 1)))
    assert meet.reachable.all() and meet.error_m.max() < 1e-12


# --- IK round trips ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("finger", [1, 2, 3])
def test_ik_round_trip(finger: int) -> None:
    dims, limits = tf.FINGER_DIMS[finger - 1], tf.FINGER_LIMITS[finger - 1]
    theta = random_theta((N_ROUND_TRIP,), seed=finger, lower=np.array(limits.lower), upper=np.array(limits.upper))
    p = tf.fingertip(theta, dims)
    assert (p[:, 0] < 0).sum() > 50  # the workspace behind the base (θ1-flip branch) is sampled
    result = tf.inverse(p, dims, limits)
    assert result.reachable.all()
    assert result.error_m.max() < 1e-9
    assert np.abs(result.p_reached - p).max() < 1e-9
    assert np.all(result.theta >= np.array(limits.lower) - 1e-9) and np.all(
        result.theta <= np.array(limits.upper) + 1e-9
    )


def test_ik_palm_round_trip_returns_theta_prev_branch() -> None:
    theta = random_theta((2000, 3), seed=7)
    result = tf.inverse_palm(tf.fingertips_palm(theta), theta_prev=theta)
    assert result.theta.shape == (2000, 3, 3) and result.reachable.shape == (2000, 3)
    assert result.reachable.all() and result.error_m.max() < 1e-9
    assert np.abs(result.theta - theta).max() < 1e-6  # the branch nearest theta_prev is theta itself


def test_ik_batch_shapes() -> None:
    result = tf.inverse(tf.fingertip(random_theta((4, 5), seed=3)))
    assert result.theta.shape == (4, 5, 3) and result.p_reached.shape == (4, 5, 3)
    assert result.reachable.shape == (4, 5) and result.error_m.shape == (4, 5)


# --- IK branches --------------------------------------------------------------------------------------------


def test_theta1_flip_branch() -> None:
    """Curled past the base, the tip's azimuth is θ1 + π (outside ±30°); IK takes θ1 with ρ < 0."""
    theta = np.array([0.2, math.radians(95.0), math.radians(105.0)])
    p = tf.fingertip(theta)
    assert p[0] < 0 and abs(math.atan2(p[1], p[0])) > math.radians(30.0)
    result = tf.inverse(p, theta_prev=theta)
    assert result.reachable
    np.testing.assert_allclose(result.theta, theta, atol=1e-9)
    assert result.error_m < 1e-12


def test_elbow_branches_follow_theta_prev() -> None:
    theta_a = np.array([0.1, 0.4, 0.1])  # θ3 small: its mirror −θ3 is within the limits too
    offset = math.atan2(L3 * math.sin(0.1), L2 + L3 * math.cos(0.1))
    theta_b = np.array([0.1, 0.4 + 2 * offset, -0.1])
    p = tf.fingertip(theta_a)
    np.testing.assert_allclose(tf.fingertip(theta_b), p, atol=1e-15)
    for theta in (theta_a, theta_b):
        result = tf.inverse(p, theta_prev=theta)
        assert result.reachable and result.error_m < 1e-12
        np.testing.assert_allclose(result.theta, theta, atol=1e-12)


def test_elbow_branch_outside_limits_is_not_taken() -> None:
    theta = np.array([0.0, 0.3, 1.0])
    mirrored_prev = np.array([0.0, 1.2, -1.0])  # near the −θ3 branch, which is beyond θ3's −10°
    result = tf.inverse(tf.fingertip(theta), theta_prev=mirrored_prev)
    assert result.reachable
    np.testing.assert_allclose(result.theta, theta, atol=1e-12)


def test_singular_target_on_abduction_axis_keeps_theta1() -> None:
    p = np.array([0.0, 0.0, -0.06])  # on the base z axis: every θ1 reaches it
    kept = tf.inverse(p, theta_prev=np.array([0.25, 1.0, 1.5]))
    assert kept.reachable and kept.error_m < 1e-12
    assert kept.theta[0] == 0.25
    default = tf.inverse(p)
    assert default.reachable and default.error_m < 1e-12 and default.theta[0] == 0.0


def test_too_far_returns_boundary_point_along_direction() -> None:
    theta1, angle = 0.1, math.radians(20.0)
    p = joint2(theta1) + in_plane(theta1, angle, 0.2)
    result = tf.inverse(p)
    assert not result.reachable
    np.testing.assert_allclose(result.p_reached, joint2(theta1) + in_plane(theta1, angle, L2 + L3), atol=1e-12)
    assert result.error_m == pytest.approx(0.2 - (L2 + L3), abs=1e-12)
    np.testing.assert_allclose(result.theta, [theta1, angle, 0.0], atol=1e-12)


def test_too_close_returns_inner_boundary_point() -> None:
    theta1, angle = -0.2, math.radians(80.0)
    p = joint2(theta1) + in_plane(theta1, angle, 0.004)  # inside the l2 − l3 = 1 cm hole around joint 2
    # θ1 kept to ±30° (else its flipped branch, whose joint 2 is 2·l1 away, reaches the point); flexion free: the
    # finger folds flat, θ3 = ±π.
    free_flexion = tf.JointLimits((LOWER[0], -math.pi, -math.pi), (UPPER[0], math.pi, math.pi))
    folded = tf.inverse(p, limits=free_flexion)
    assert not folded.reachable
    np.testing.assert_allclose(folded.p_reached, joint2(theta1) + in_plane(theta1, angle, L2 - L3), atol=1e-12)
    assert folded.error_m == pytest.approx(L2 - L3 - 0.004, abs=1e-12)
    limited = tf.inverse(p)  # θ3 stops at 110°: the nearest point the limits allow, on the same ray
    assert not limited.reachable
    assert limited.theta[2] == pytest.approx(tf.LIMITS.upper[2], abs=0)
    r_min = math.sqrt(L2**2 + L3**2 + 2 * L2 * L3 * math.cos(tf.LIMITS.upper[2]))
    np.testing.assert_allclose(limited.p_reached, joint2(theta1) + in_plane(theta1, angle, r_min), atol=1e-12)
    assert limited.error_m == pytest.approx(r_min - 0.004, abs=1e-12)


def test_theta1_out_of_limits_clamps_and_projects() -> None:
    p = tf.fingertip([math.radians(50.0), 0.5, 0.6])
    result = tf.inverse(p)
    assert not result.reachable
    assert result.theta[0] == tf.LIMITS.upper[0]
    normal = rot_z(tf.LIMITS.upper[0]) @ np.array([0.0, 1.0, 0.0])  # of the finger plane at θ1 = 30°
    np.testing.assert_allclose(result.p_reached, p - normal * (normal @ p), atol=1e-12)
    assert result.error_m == pytest.approx(abs(normal @ p), abs=1e-12)
    assert tf.inverse(p, limits=None).reachable  # the limit, not reach, was the problem


def test_flexion_out_of_limits_clamps_and_reports() -> None:
    theta = np.array([0.0, -0.6, 0.0])  # hyperextended past θ2's −10° on either elbow branch
    p = tf.fingertip(theta)
    result = tf.inverse(p)
    assert not result.reachable
    assert np.all(result.theta >= LOWER) and np.all(result.theta <= UPPER)
    np.testing.assert_allclose(result.p_reached, tf.fingertip(result.theta), atol=1e-15)
    assert result.error_m == pytest.approx(np.linalg.norm(result.p_reached - p), abs=1e-15)
    naive = np.linalg.norm(tf.fingertip(np.clip(theta, LOWER, UPPER)) - p)
    assert 0.01 < result.error_m <= naive  # θ3 re-aimed after θ2 hit its limit: no worse than clipping


def test_never_nan_on_finite_input() -> None:
    rng = np.random.default_rng(5)
    p = np.concatenate(
        [
            rng.normal(scale=0.1, size=(2000, 3)),
            rng.normal(scale=1e6, size=(100, 3)),
            [[0.0, 0.0, 0.0], [L1, 0.0, 0.0], [0.0, 0.0, 1.0], [-L1, 0.0, 0.0], [1e-300, 0.0, 0.0]],
        ]
    )
    result = tf.inverse(p)
    for value in (result.theta, result.p_reached, result.error_m):
        assert np.all(np.isfinite(value))
    np.testing.assert_allclose(result.p_reached, tf.fingertip(result.theta), atol=1e-15)


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: tf.inverse([0.05, np.nan, 0.0]), "p"),
        (lambda: tf.inverse([0.05, 0.0, 0.0], theta_prev=[0.0, np.inf, 0.0]), "theta_prev"),
        (lambda: tf.fingertip([0.0, 0.0]), "theta"),
        (lambda: tf.finger_transform([0.0, np.nan, 0.0]), "theta"),
        (lambda: tf.fingertips_palm(np.zeros((2, 3))), "theta"),
        (lambda: tf.inverse_palm(np.full((3, 3), np.inf)), "p_palm_tips"),
        (lambda: tf.FingerDims(0.02, -0.05, 0.04), "l2"),
    ],
)
def test_bad_input_raises_invalid_input(call, field: str) -> None:
    with pytest.raises(InvalidInput, match=field):
        call()


# --- URDF ---------------------------------------------------------------------------------------------------


def test_committed_urdf_matches_generator(tmp_path: Path) -> None:
    subprocess.run([sys.executable, str(GENERATOR), "--out-dir", str(tmp_path)], check=True)
    assert (tmp_path / URDF.name).read_text(encoding="utf-8") == URDF.read_text(encoding="utf-8"), (
        "urdf/three_finger_hand.urdf is stale: run python urdf/make_three_finger.py"
    )
    assert "<mesh" not in URDF.read_text(encoding="utf-8")


def test_urdf_kinematics_match_fingertips_palm() -> None:
    model = load_kinematic_model(URDF, JOINT_NAMES, "palm", TIP_LINKS)
    theta = random_theta((500, 3), seed=11)
    p_palm_tips, _, _ = forward_points(model, torch.from_numpy(theta.reshape(500, 9)), jacobian=False)
    assert np.abs(p_palm_tips.numpy() - tf.fingertips_palm(theta)).max() < 1e-9
    lower, upper = read_urdf_limits(URDF, JOINT_NAMES)
    np.testing.assert_array_equal(lower, np.tile(LOWER, 3))
    np.testing.assert_array_equal(upper, np.tile(UPPER, 3))


def test_pybullet_loads_urdf(capfd) -> None:
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(URDF), useFixedBase=True, physicsClientId=client)
        n = pybullet.getNumJoints(body, physicsClientId=client)
        infos = [pybullet.getJointInfo(body, j, physicsClientId=client) for j in range(n)]
        theta = random_theta((3,), seed=13)
        revolute = [j for j in range(n) if infos[j][2] == pybullet.JOINT_REVOLUTE]
        for j, q in zip(revolute, theta.reshape(9), strict=True):
            pybullet.resetJointState(body, j, q, physicsClientId=client)
        tips = [next(j for j in range(n) if infos[j][12].decode() == name) for name in TIP_LINKS]
        p_palm_tips = [
            pybullet.getLinkState(body, j, computeForwardKinematics=True, physicsClientId=client)[4] for j in tips
        ]
    finally:
        pybullet.disconnect(client)
    out, err = capfd.readouterr()
    assert "warning" not in (out + err).lower() and "no inertial" not in (out + err).lower()
    assert [infos[j][1].decode() for j in revolute] == JOINT_NAMES
    np.testing.assert_allclose([infos[j][8] for j in revolute], np.tile(LOWER, 3))
    np.testing.assert_allclose([infos[j][9] for j in revolute], np.tile(UPPER, 3))
    # PyBullet hands link states back through float32 (~1e-9 m at this scale): 1e-9 would test its rounding.
    assert np.abs(np.array(p_palm_tips) - tf.fingertips_palm(theta)).max() < 1e-7
