"""The finger model: forward and inverse kinematics agree; the seed's θ1 reading is pinned; the DIP coupling,
a tip curled behind its base and unreachable poses behave as the docstring says."""

import numpy as np
import pytest

from handretarget.errors import InvalidInput
from handretarget.human.exoskeleton.finger import FingerLengths, NoiseModel, couple, forward, inverse

F = FingerLengths(0.045, 0.026, 0.021, 0.36)


def random_theta(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    theta = np.stack([rng.uniform(-0.35, 0.35, n), rng.uniform(0.0, 1.5, n), rng.uniform(0.0, 1.9, n),
                      np.zeros(n)], -1)  # fmt: skip
    return couple(theta, F)


def test_inverse_undoes_forward_including_fists() -> None:
    theta = random_theta(2000)
    ik = inverse(forward(theta, F), F)
    assert ik.reachable.all() and ik.behind.any()  # some of these tips curl behind the base
    assert np.abs(ik.theta - theta).max() < 1e-9


def test_forward_is_the_documented_chain() -> None:
    expected = np.eye(4)
    expected[0, 3] = F.total  # straight: {B}'s axes, d1 + d2 + d3 out along x_B
    np.testing.assert_allclose(forward(np.zeros(4), F), expected)
    bent = forward(np.array([0.0, np.pi / 2, 0.0, 0.0]), F)  # MCP flexed 90°: the finger points to −z_B
    np.testing.assert_allclose(bent[:3, 3], [0.0, 0.0, -F.total], atol=1e-15)
    np.testing.assert_allclose(bent[:3, 0], [0.0, 0.0, -1.0], atol=1e-15)  # x_EE along the distal phalanx
    turned = forward(np.array([0.3, 0.0, 0.0, 0.0]), F)  # abduction turns toward +y_B
    assert turned[1, 3] > 0 and turned[1, 3] == pytest.approx(F.total * np.sin(0.3))


def test_theta1_is_atan2_of_r24_and_r14() -> None:
    """The printed θ1 collapsed two symbols ("atan(ε/ε)"); atan2(r24, r14) is the reading, and the other
    order (atan2(r14, r24)) answers a different angle: this test tells them apart."""
    theta = np.array([[0.2, 0.4, 0.5, 0.18]])
    T = forward(theta, F)
    assert np.arctan2(T[0, 1, 3], T[0, 0, 3]) == pytest.approx(0.2)
    assert abs(np.arctan2(T[0, 0, 3], T[0, 1, 3]) - 0.2) > 1.0
    assert inverse(T, F).theta[0, 0] == pytest.approx(0.2, abs=1e-12)


def test_the_distal_joint_is_kappa_times_the_pip() -> None:
    theta = np.array([[0.0, 0.3, 0.8, 0.8 * 0.5]])  # a DIP that does not follow κ: the IK answers κ·PIP
    ik = inverse(forward(theta, F), F)
    assert ik.theta[0, 3] == pytest.approx(F.kappa * ik.theta[0, 2])
    np.testing.assert_allclose(ik.theta[0, 1:3], theta[0, 1:3], atol=1e-9)  # MCP, PIP from the DIP's position


def test_unreachable_poses_are_flagged_with_finite_nearest_answers() -> None:
    T = forward(np.array([[0.1, 0.4, 0.6, 0.6 * F.kappa], [0.1, 0.4, 0.6, 0.6 * F.kappa]]), F)
    T[0, :3, 3] *= 1.6  # too far: the DIP beyond d1 + d2
    T[1, :3, 3] = F.d3 * T[1, :3, 0]  # too close: the DIP on the base, nearer than |d1 − d2|
    ik = inverse(T, F)
    assert not ik.reachable.any()
    assert (ik.error_m > 0.005).all() and np.isfinite(ik.theta).all()
    assert ik.error_m[1] == pytest.approx(F.d1 - F.d2)


def test_never_a_nan_on_the_abduction_axis() -> None:
    T = forward(np.array([[0.0, np.pi / 2, 0.0, 0.0]]), F)  # the tip straight below the base: azimuth undefined
    T[0, :2, 3] = 0.0
    ik = inverse(T, F)
    assert np.isfinite(ik.theta).all()
    assert ik.theta[0, 0] == pytest.approx(0.0, abs=1e-12)  # θ1 from the flexion axis there


def test_the_fused_inverse_is_exact_on_exact_poses_and_steadier_on_noisy_ones() -> None:
    theta = random_theta(400, seed=3)
    T = forward(theta, F)
    np.testing.assert_allclose(inverse(T, F, NoiseModel()).theta, theta, atol=1e-6)
    rng = np.random.default_rng(4)
    noisy = T.copy()
    noisy[:, :3, 3] += rng.normal(0.0, 0.0005, (len(T), 3))
    straight = theta[:, 2] < 0.3  # a nearly straight PIP: the law of cosines is flat there
    closed = np.abs(inverse(noisy, F).theta[:, 2] - theta[:, 2])
    fused = np.abs(inverse(noisy, F, NoiseModel()).theta[:, 2] - theta[:, 2])
    print(f"PIP error RMS, nearly straight: closed form {np.degrees(np.sqrt((closed[straight] ** 2).mean())):.2f}°, "
          f"fused {np.degrees(np.sqrt((fused[straight] ** 2).mean())):.2f}°")
    assert np.sqrt((fused[straight] ** 2).mean()) < 0.5 * np.sqrt((closed[straight] ** 2).mean())


def test_a_dip_far_off_the_coupling_is_flagged_and_the_closed_form_is_exact_there() -> None:
    theta = np.array([[0.0, 0.3, 0.5, -0.35], [0.1, 0.4, 0.9, -1.0], [0.1, 0.4, 0.9, 0.9 * F.kappa]])
    T = forward(theta, F)
    fused = inverse(T, F, NoiseModel())
    assert fused.consistent.tolist() == [False, False, True]  # hyperextended DIPs: the estimates disagree
    assert (fused.theta[:, 2] >= 0).all()
    closed = inverse(T, F)
    np.testing.assert_allclose(closed.theta[:, :3], theta[:, :3], atol=1e-9)
    assert closed.consistent.all()


def test_the_fused_inverse_stays_in_the_model_s_range_under_noise() -> None:
    theta = random_theta(5000, seed=5)
    T = forward(theta, F)
    rng = np.random.default_rng(6)
    T[:, :3, 3] += rng.normal(0.0, 0.0005, (len(T), 3))
    axis = rng.normal(size=(len(T), 3))
    angle = np.radians(0.5) * rng.normal(size=len(T))
    for i in range(len(T)):  # and a rotation of N(0, 0.5°) about a random axis
        k = axis[i] / np.linalg.norm(axis[i])
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        T[i, :3, :3] = (np.eye(3) + np.sin(angle[i]) * K + (1 - np.cos(angle[i])) * K @ K) @ T[i, :3, :3]
    ik = inverse(T, F, NoiseModel())
    assert np.isfinite(ik.theta).all() and (ik.theta[:, 2] >= 0).all() and (ik.theta[:, 2] <= np.pi).all()
    closed = inverse(T, F)
    err = np.degrees(np.sqrt(((ik.theta[:, 1:3] - theta[:, 1:3]) ** 2).mean(0)))
    err_closed = np.degrees(np.sqrt(((closed.theta[:, 1:3] - theta[:, 1:3]) ** 2).mean(0)))
    print(f"MCP, PIP RMS: fused {err.round(2)}°, closed form {err_closed.round(2)}°")
    assert (err < err_closed).all()


@pytest.mark.parametrize("lengths", [(0.0, 0.026, 0.021), (0.045, np.nan, 0.021), (0.045, 0.026, -0.02)],
                         ids=["zero", "nan", "negative"])  # fmt: skip
def test_bad_lengths_are_refused_before_anything_divides_by_them(lengths) -> None:
    with pytest.raises(InvalidInput, match="positive finite length"):
        FingerLengths(*lengths, kappa=0.36)


def test_a_noise_model_needs_positive_sigmas() -> None:
    with pytest.raises(InvalidInput, match="positive and finite"):
        NoiseModel(0.0, 0.0)


def test_equal_phalanges_folded_flat_give_no_error() -> None:
    same = FingerLengths(0.03, 0.03, 0.02, 0.36)
    T = forward(np.array([[0.0, 0.2, np.pi, 0.0]]), same)  # the DIP back on the base
    assert np.isfinite(inverse(T, same, NoiseModel()).theta).all()
