"""Keypoints → the parametric hand's joint angles: exact on the model's own keypoints, steady under noise, and
the state completion mappers rely on."""

import numpy as np
import pytest

from handretarget.human.derive import complete
from handretarget.human.fit_hand import fit_joint_angles
from handretarget.human.hand_model import HandShape, HumanHandModel
from handretarget.human.state import HandState


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("hand_length", [0.16, 0.2])
def test_the_model_s_own_keypoints_give_back_its_angles(side: str, hand_length: float) -> None:
    model = HumanHandModel(HandShape(hand_length=hand_length, side=side))
    q = model.lower + np.random.default_rng(2).random((300, 20)) * (model.upper - model.lower)
    np.testing.assert_allclose(fit_joint_angles(model.keypoints(q), side), q, atol=1e-9)


def test_noise_moves_the_angles_by_degrees_not_more() -> None:
    model = HumanHandModel()
    q = model.clip(model.rest_pose() + np.random.default_rng(3).normal(0.0, 0.2, (200, 20)))
    noisy = model.keypoints(q) + np.random.default_rng(4).normal(0.0, 0.001, (200, 21, 3))
    err = np.degrees(np.sqrt(((fit_joint_angles(noisy) - q) ** 2).mean(0)))
    print(f"1 mm keypoint noise: joint RMS error {err.min():.1f}–{err.max():.1f}°")
    assert err.max() < 15.0 and np.median(err) < 6.0


def test_complete_fits_only_what_is_asked_and_missing() -> None:
    model = HumanHandModel()
    kp = model.keypoints(model.rest_pose())[None]
    keypoints_only = HandState("right", kp, single=True)
    assert complete(keypoints_only, {"keypoints"}) is keypoints_only
    filled = complete(keypoints_only, {"joint_angles"})
    np.testing.assert_allclose(filled.joint_angles[0], model.rest_pose(), atol=1e-9)
    assert filled.single and filled.p_wrist_keypoints is kp
    given = HandState("right", kp, joint_angles=np.zeros((1, 20)))
    assert complete(given, {"joint_angles"}) is given  # measured angles are never replaced by fitted ones


@pytest.mark.parametrize("side", ["right", "left"])
def test_flexion_past_90_degrees_keeps_its_branch(side: str) -> None:
    """Beyond 90° at the MCP the proximal bone points backward; the same keypoints also fit the abduction
    turned by 180° with every flexion mirrored, which must never be chosen."""
    model = HumanHandModel(HandShape(side=side))
    q = np.tile(model.rest_pose(), (5, 1))
    for k, mcp in enumerate((85.0, 95.0, 110.0, 130.0, 150.0)):
        q[k, 4:8] = np.radians([10.0, mcp, 60.0, 40.0])  # the index: abd, MCP, PIP, DIP
        q[k, 1] = np.radians(min(mcp, 130.0) - 60.0)  # thumb CMC flexion, 25…70°
    np.testing.assert_allclose(fit_joint_angles(model.keypoints(q), side), q, atol=1e-9)


def test_a_noisy_fist_does_not_flip() -> None:
    model = HumanHandModel()
    fist = model.clip(model.rest_pose() + np.radians([0, 0, 30, 20] + [0, 75, 80, 50] * 4))
    noisy = model.keypoints(np.tile(fist, (300, 1))) + np.random.default_rng(5).normal(0.0, 0.002, (300, 21, 3))
    q = fit_joint_angles(noisy)
    assert np.abs(np.diff(q, axis=0)).max() < np.radians(60.0)  # no frame-to-frame jump of a half turn
    assert (q[:, [6, 10, 14, 18]] > np.radians(40.0)).all()  # PIPs stay flexed


def test_bones_along_the_flexion_direction_give_zero_abduction() -> None:
    model = HumanHandModel()
    q = np.zeros(20)
    q[4:8] = [0.3, np.pi / 2, 0.0, 0.0]  # the index straight out along the palm normal
    fitted = fit_joint_angles(model.keypoints(q)[None])[0]
    assert fitted[4] == 0.0 and fitted[5] == pytest.approx(np.pi / 2)
