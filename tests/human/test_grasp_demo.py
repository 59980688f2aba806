"""Grasp demonstrations: synergies close the thumb onto the fingers, and the phases move the wrist as stated."""

import numpy as np
import pytest

from handretarget.errors import InvalidInput
from handretarget.human.grasp_demo import GRASPS, LIFT_M, REACH_M, grasp_demonstration, synergy
from handretarget.human.hand_model import TIP_KEYPOINTS, HandShape, HumanHandModel

WORKING = {"power": [1, 2, 3, 4], "tripod": [1, 2], "pinch": [1]}


@pytest.mark.parametrize("grasp", GRASPS)
def test_synergy_brings_thumb_and_working_fingers_together(grasp):
    model = HumanHandModel(HandShape())
    tips = model.keypoints(synergy(grasp, model, np.linspace(0.0, 1.0, 21)))[:, list(TIP_KEYPOINTS)]
    gap = np.linalg.norm(tips[:, 0] - tips[:, WORKING[grasp]].mean(1), axis=-1)
    assert (np.diff(gap) < 1e-3).all()  # closing never opens the grasp (the power thumb stalls at the end)
    assert gap[-1] < 0.7 * gap[0]
    q = synergy(grasp, model, [0.0, 1.0])
    assert (q >= model.lower - 1e-12).all() and (q <= model.upper + 1e-12).all()


def test_pinch_closes_to_touching_tips():
    model = HumanHandModel(HandShape())
    p = model.keypoints(synergy("pinch", model, 1.0))[0]
    assert np.linalg.norm(p[4] - p[8]) < 1e-9


def test_demonstration_reaches_closes_lifts_and_holds():
    p_grasp = np.array([0.1, 0.2, 0.3])
    demo = grasp_demonstration("tripod", 0.8, p_world_wrist_grasp=p_grasp, noise=0.0)
    s = demo.phase_starts
    np.testing.assert_allclose(demo.p_world_wrist[0], p_grasp + [0, 0, REACH_M])
    np.testing.assert_allclose(demo.p_world_wrist[s["close"]], p_grasp)
    np.testing.assert_allclose(demo.p_world_wrist[-1], p_grasp + [0, 0, LIFT_M])
    np.testing.assert_allclose(demo.keypoints[:, 0], demo.p_world_wrist, atol=1e-12)  # keypoint 0 is the wrist
    assert demo.closure[s["close"]] == 0.0 and demo.closure[-1] == demo.closure_final == 0.8
    # palm down: the palm normal (wrist x) points to −z, so closing moves the fingertips down
    tips_z = demo.keypoints[:, 8, 2] - demo.p_world_wrist[:, 2]
    assert tips_z[s["settle"]] < tips_z[s["close"]] - 0.02


def test_noise_is_seeded():
    kw = {"p_world_wrist_grasp": np.zeros(3), "noise": 0.002}
    a = grasp_demonstration("pinch", 0.5, rng=np.random.default_rng(5), **kw).keypoints
    b = grasp_demonstration("pinch", 0.5, rng=np.random.default_rng(5), **kw).keypoints
    c = grasp_demonstration("pinch", 0.5, rng=np.random.default_rng(6), **kw).keypoints
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1e-4


def test_bad_grasp_and_closure():
    with pytest.raises(InvalidInput, match="power"):
        grasp_demonstration("fist", 0.5, p_world_wrist_grasp=np.zeros(3))
    with pytest.raises(InvalidInput, match="closure"):
        grasp_demonstration("power", 1.5, p_world_wrist_grasp=np.zeros(3))
    with pytest.raises(InvalidInput, match="closure"):
        grasp_demonstration("power", float("nan"), p_world_wrist_grasp=np.zeros(3))
