"""Grasp demonstrations: closure grows as the object shrinks, and the phases move the wrist as stated."""

import numpy as np
import pytest

from app.errors import InvalidInput
from app.human.grasp_demo import GRASPS, LIFT_M, REACH_M, aperture, closure_for, grasp_demonstration
from app.human.hand_model import HandShape, HumanHandModel


@pytest.mark.parametrize("grasp", GRASPS)
def test_aperture_shrinks_as_the_hand_closes(grasp):
    a = aperture(grasp, HumanHandModel(HandShape()), np.linspace(0.0, 1.0, 21))
    assert (np.diff(a) < 0).all()


def test_pinch_closes_to_touching_tips():
    model = HumanHandModel(HandShape())
    assert aperture("pinch", model, np.array([1.0]))[0] < 1e-9
    assert closure_for("pinch", model, 0.0) == 1.0


@pytest.mark.parametrize("grasp", GRASPS)
def test_smaller_objects_get_a_tighter_grasp(grasp):
    model = HumanHandModel(HandShape())
    widths = [0.09, 0.07, 0.05]
    closures = [closure_for(grasp, model, w) for w in widths]
    assert closures[0] < closures[1] < closures[2]


def test_demonstration_reaches_closes_lifts_and_holds():
    p_grasp = np.array([0.1, 0.2, 0.3])
    demo = grasp_demonstration(
        "tripod", 0.05, p_world_wrist_grasp=p_grasp, robot_hand_length=0.24, noise=0.0, rng=np.random.default_rng(1)
    )
    s = demo.phase_starts
    np.testing.assert_allclose(demo.p_world_wrist[0], p_grasp + [0, 0, REACH_M])
    np.testing.assert_allclose(demo.p_world_wrist[s["close"]], p_grasp)
    np.testing.assert_allclose(demo.p_world_wrist[-1], p_grasp + [0, 0, LIFT_M])
    np.testing.assert_allclose(demo.keypoints[:, 0], demo.p_world_wrist, atol=1e-12)  # keypoint 0 is the wrist
    assert demo.closure[s["close"]] == 0.0 and demo.closure[-1] == demo.closure_final > 0.3
    # palm down: the palm normal (wrist x) points to −z, so closing moves the fingertips down
    tips_z = demo.keypoints[:, 8, 2] - demo.p_world_wrist[:, 2]
    assert tips_z[s["settle"]] < tips_z[s["close"]] - 0.02


def test_noise_is_seeded():
    kw = {"p_world_wrist_grasp": np.zeros(3), "robot_hand_length": 0.24, "noise": 0.002}
    a = grasp_demonstration("pinch", 0.03, rng=np.random.default_rng(5), **kw).keypoints
    b = grasp_demonstration("pinch", 0.03, rng=np.random.default_rng(5), **kw).keypoints
    c = grasp_demonstration("pinch", 0.03, rng=np.random.default_rng(6), **kw).keypoints
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1e-4


def test_bad_grasp_and_width():
    kw = {"p_world_wrist_grasp": np.zeros(3), "robot_hand_length": 0.24}
    with pytest.raises(InvalidInput, match="power"):
        grasp_demonstration("fist", 0.05, **kw)
    with pytest.raises(InvalidInput, match="width"):
        grasp_demonstration("power", float("nan"), **kw)
