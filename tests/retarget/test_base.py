"""The mapper interface: a new mapper is its config and two solve steps; inputs arrive as a HandState, and a
mapper refuses one that lacks a part it needs."""

from __future__ import annotations

import numpy as np
import pytest

from handretarget.errors import InvalidInput, MissingInput
from handretarget.human.glove import Glove, GloveCalibration
from handretarget.human.hand_model import HumanHandModel
from handretarget.human.state import HandState
from handretarget.human.tip_poses import tip_poses as tip_poses_in_aux
from handretarget.retarget.filters import FilterParams


def test_a_new_mapper_streams_batches_and_runs_sequences(tip_mapper, tips) -> None:
    heights = np.array([[0.01, 0.2, -0.1], [0.02, 0.03, 0.04], [0.05, 0.06, 0.07]])
    state = HandState("right", T_aux_tips=tips(heights))
    expected = np.clip(heights, 0.0, 0.1)
    np.testing.assert_array_equal(tip_mapper.retarget_batch(state).qpos, expected)
    seq = tip_mapper.retarget_batch(state, sequence=True)  # the base's sequence: step after step
    np.testing.assert_array_equal(seq.qpos, expected)
    assert seq.iterations.tolist() == [1, 2, 3]
    session = tip_mapper.new_session()
    one = [session.retarget(HandState("right", T_aux_tips=tips(h), single=True)) for h in heights]
    assert [r.iterations for r in one] == [1, 2, 3]
    session.reset()
    assert session.retarget(HandState("right", T_aux_tips=tips(heights[0]), single=True)).iterations == 1


def test_a_mapper_refuses_an_input_without_the_part_it_needs(tip_mapper) -> None:
    angles_only = HandState("right", joint_angles=np.zeros((1, 20)), single=True)
    with pytest.raises(MissingInput, match=r"the tip_height mapper \(tips\) needs fingertip_poses; this input "
                       r"carries only joint_angles"):  # fmt: skip
        tip_mapper.retarget(angles_only)


def test_keypoints_and_a_glove_reach_a_mapper_of_fingertip_poses(tip_mapper) -> None:
    """Fingertip poses are derived from keypoints (handretarget.human.derive): a camera's or a glove's."""
    model = HumanHandModel()
    q = model.rest_pose()
    expected = np.clip(tip_poses_in_aux(model.keypoints(q)[None], q[None], "right")[0, :3, 2, 3], 0.0, 0.1)
    np.testing.assert_allclose(tip_mapper.retarget(model.keypoints(q), frame="wrist").qpos, expected, atol=1e-9)
    glove = Glove(GloveCalibration.load("cyberglove_18")).state(np.full(18, 128.0))
    assert tip_mapper.retarget_batch(glove).qpos.shape == (1, 3)


def test_a_state_of_the_other_hand_or_of_several_frames_is_refused_when_streaming(tip_mapper, tips) -> None:
    with pytest.raises(InvalidInput, match="a left hand; tips follows a right hand"):
        tip_mapper.retarget(HandState("left", T_aux_tips=tips([0.0, 0.0, 0.0]), single=True))
    with pytest.raises(InvalidInput, match="the streaming path takes one hand"):
        tip_mapper.retarget(HandState("right", T_aux_tips=tips([[0.0] * 3] * 2)))


def test_the_session_filters_what_step_answers(tip_mapper, tips) -> None:
    lowpass = type(tip_mapper)(tip_mapper.config.model_copy(update={"filter": FilterParams(kind="lowpass", alpha=0.5)}))
    session = lowpass.new_session()
    first = session.retarget(HandState("right", T_aux_tips=tips([0.0, 0.0, 0.0]), single=True))
    second = session.retarget(HandState("right", T_aux_tips=tips([0.1, 0.1, 0.1]), single=True))
    np.testing.assert_allclose(first.qpos, 0.0)
    np.testing.assert_allclose(second.qpos_raw, 0.1)
    np.testing.assert_allclose(second.qpos, 0.05)


def test_an_empty_state_names_the_parts() -> None:
    with pytest.raises(MissingInput, match="keypoints, joint_angles, fingertip_poses"):
        HandState("right")


def test_a_glove_state_drives_the_vector_mapper_as_its_keypoints_do(right_retargeter) -> None:
    glove = Glove(GloveCalibration.load("cyberglove_18"))
    raw = np.linspace(60.0, 200.0, 18)
    state = glove.state(raw)
    assert state.parts() == ("keypoints", "joint_angles") and state.single
    np.testing.assert_array_equal(state.joint_angles[0], glove.joint_angles(raw)[0])
    by_state = right_retargeter.new_session().retarget(state)
    by_keypoints = right_retargeter.new_session().retarget(glove.keypoints(raw), frame="wrist")
    np.testing.assert_array_equal(by_state.qpos, by_keypoints.qpos)
    batch = right_retargeter.retarget_batch(glove.state(np.stack([raw, raw[::-1]])))
    assert batch.qpos.shape == (2, 16)
