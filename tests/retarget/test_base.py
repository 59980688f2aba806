"""The mapper interface: a new mapper is its config and two solve steps; inputs arrive as a HandState, and a
mapper refuses one that lacks a part it needs."""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
import pytest

from app.config import MODELS_DIR, MapperConfig
from app.errors import InvalidInput, MissingInput
from app.human.glove import Glove, GloveCalibration
from app.human.state import HandState
from app.retarget.base import BatchResult, MapperBase, Step
from app.retarget.filters import FilterParams

N_TIPS = 3


class TipConfig(MapperConfig):
    mapper: Literal["tip_height"] = "tip_height"


class TipHeight(MapperBase):
    """A toy mapper of fingertip poses: each joint is its fingertip's height, clipped into [0, 0.1]; the
    streamed answer also counts the frames the session has seen (what ``step`` carries)."""

    KIND: ClassVar[str] = "tip_height"
    Config: ClassVar[type] = TipConfig
    needs = frozenset({"fingertip_poses"})

    def __init__(self, config: TipConfig):
        super().__init__(config, np.zeros(N_TIPS), np.full(N_TIPS, 0.1))

    def _q(self, state: HandState) -> np.ndarray:
        return np.clip(state.T_device_tips[:, :, 2, 3], self.lower, self.upper)

    def step(self, state, previous):
        seen = 1 if previous is None else previous + 1
        return Step(self._q(state)[0], 0.0, seen, True), seen

    def solve_batch(self, state, **options):
        q = self._q(state)
        return BatchResult(q, np.zeros(len(q)), np.zeros(len(q), dtype=np.int64), np.ones(len(q), dtype=bool))


def tips(heights) -> np.ndarray:
    """(T, 3) heights → (T, 3, 4, 4) fingertip poses."""
    heights = np.atleast_2d(heights)
    T = np.tile(np.eye(4), (*heights.shape, 1, 1))
    T[..., 2, 3] = heights
    return T


@pytest.fixture
def mapper() -> TipHeight:
    return TipHeight(TipConfig(name="tips", urdf=MODELS_DIR, hand="right", joint_names=("a", "b", "c")))


def test_a_new_mapper_streams_batches_and_runs_sequences(mapper) -> None:
    heights = np.array([[0.01, 0.2, -0.1], [0.02, 0.03, 0.04], [0.05, 0.06, 0.07]])
    state = HandState("right", T_device_tips=tips(heights))
    expected = np.clip(heights, 0.0, 0.1)
    np.testing.assert_array_equal(mapper.retarget_batch(state).qpos, expected)
    seq = mapper.retarget_batch(state, sequence=True)  # the base's sequence: step after step
    np.testing.assert_array_equal(seq.qpos, expected)
    assert seq.iterations.tolist() == [1, 2, 3]
    session = mapper.new_session()
    one = [session.retarget(HandState("right", T_device_tips=tips(h), single=True)) for h in heights]
    assert [r.iterations for r in one] == [1, 2, 3]
    session.reset()
    assert session.retarget(HandState("right", T_device_tips=tips(heights[0]), single=True)).iterations == 1


def test_a_mapper_refuses_an_input_without_the_part_it_needs(mapper) -> None:
    hand = np.zeros((21, 3))
    with pytest.raises(MissingInput, match=r"the tip_height mapper \(tips\) needs fingertip_poses; this input "
                       r"carries only keypoints"):  # fmt: skip
        mapper.retarget(hand, frame="wrist")
    glove = Glove(GloveCalibration.load("cyberglove_18")).state(np.full(18, 128.0))
    with pytest.raises(MissingInput, match="carries only keypoints, joint_angles"):
        mapper.retarget_batch(glove)


def test_a_state_of_the_other_hand_or_of_several_frames_is_refused_when_streaming(mapper) -> None:
    with pytest.raises(InvalidInput, match="a left hand; tips follows a right hand"):
        mapper.retarget(HandState("left", T_device_tips=tips([0.0, 0.0, 0.0]), single=True))
    with pytest.raises(InvalidInput, match="the streaming path takes one hand"):
        mapper.retarget(HandState("right", T_device_tips=tips([[0.0] * 3] * 2)))


def test_the_session_filters_what_step_answers(mapper) -> None:
    lowpass = TipHeight(mapper.config.model_copy(update={"filter": FilterParams(kind="lowpass", alpha=0.5)}))
    session = lowpass.new_session()
    first = session.retarget(HandState("right", T_device_tips=tips([0.0, 0.0, 0.0]), single=True))
    second = session.retarget(HandState("right", T_device_tips=tips([0.1, 0.1, 0.1]), single=True))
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
