"""The five-to-three mapper: open opens, curling closes, scale and pose invariance, flags, dispatch, service."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from handretarget.errors import ConfigError, InvalidInput
from handretarget.human.hand_model import JOINT_NAMES, HumanHandModel
from handretarget.retarget.five_to_three import FiveToThree
from handretarget.retarget.mappers import load_mapper
from handretarget.retarget.vector import Retargeter
from handretarget.robot import three_finger as tf

MODEL = HumanHandModel()
FLEXION = np.array([not n.endswith("abd") for n in JOINT_NAMES])
STRAIGHT = np.where(FLEXION, 0.0, MODEL.rest_pose())


def hand(curl: float, model: HumanHandModel = MODEL) -> np.ndarray:
    """(21, 3) wrist frame: the straight hand with every flexion joint at ``curl`` rad."""
    return model.keypoints(model.clip(STRAIGHT + curl * FLEXION))


@pytest.fixture(scope="module")
def mapper() -> FiveToThree:
    return load_mapper("three_finger")


def test_load_mapper_picks_the_config_s_mapper(tmp_path: Path) -> None:
    assert isinstance(load_mapper("three_finger"), FiveToThree)
    assert isinstance(load_mapper("allegro_right"), Retargeter)
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nmapper: joint_space\nurdf: x.urdf\n")
    with pytest.raises(ConfigError, match="mapper: 'joint_space' is not one of"):
        load_mapper(bad)
    wrong_order = tmp_path / "order.yaml"
    wrong_order.write_text("name: o\nmapper: five_to_three\nurdf: x.urdf\njoint_names: [a, b]\n")
    with pytest.raises(ConfigError, match="joint_names"):
        load_mapper(wrong_order)


def test_a_straight_hand_opens_the_robot_hand(mapper) -> None:
    res = mapper.retarget(hand(0.0), frame="wrist")
    np.testing.assert_allclose(res.qpos, 0.0, atol=1e-7)  # a straight elbow: acos near 1 amplifies rounding
    assert res.converged and res.cost < 1e-18 and res.iterations == 0


def test_curling_closes_every_finger_monotonically(mapper) -> None:
    closing = []
    for curl in np.linspace(0.0, 0.9, 10):
        q = mapper.retarget_batch(hand(curl)[None], frame="wrist").qpos[0].reshape(3, 3)
        closing.append(q[:, 1] + q[:, 2])  # each finger's total flexion
    closing = np.array(closing)
    assert (np.diff(closing, axis=0) > 0).all(), closing
    assert (closing[-1] > 1.0).all()  # a 0.9 rad curl bends each robot finger by over a radian


def test_robot_tips_land_on_the_scaled_targets(mapper) -> None:
    p = hand(0.5)[None]
    theta, inner = mapper.solve(p)
    assert inner.reachable.all()
    p_base_tips = np.stack([tf.fingertip(theta[:, k], tf.FINGER_DIMS[k]) for k in range(3)], 1)
    np.testing.assert_allclose(p_base_tips, inner.p_base_targets, atol=1e-9)


def test_hand_size_and_pose_do_not_change_the_answer(mapper) -> None:
    p = hand(0.4)
    big = HumanHandModel(type(MODEL.shape)(hand_length=MODEL.shape.hand_length * 1.15))
    R = Rotation.from_euler("xyz", [0.4, -1.1, 2.0]).as_matrix()
    p_world = hand(0.4) @ R.T + [0.3, -0.2, 0.5]
    base = mapper.retarget_batch(p[None], frame="wrist").qpos
    np.testing.assert_allclose(mapper.retarget_batch(hand(0.4, big)[None], frame="wrist").qpos, base, atol=1e-9)
    np.testing.assert_allclose(mapper.retarget_batch(p_world[None], frame="world").qpos, base, atol=1e-9)


def test_a_left_hand_drives_a_left_config_like_its_mirror_image(mapper) -> None:
    left = FiveToThree(mapper.config.model_copy(update={"hand": "left"}))
    p_right = np.stack([hand(c) for c in (0.0, 0.4, 0.8)])
    p_left = p_right * [1.0, -1.0, 1.0]  # a left hand is the right one mirrored in y (wrist frame)
    expected = mapper.retarget_batch(p_right, frame="wrist").qpos
    for sequence in (False, True):  # the sequence path once mirrored twice
        np.testing.assert_allclose(left.retarget_batch(p_left, frame="wrist", sequence=sequence).qpos, expected)


def test_a_finger_curled_behind_its_base_keeps_the_first_joint_in_front(mapper) -> None:
    """In a fist the groups' tips end behind their bases (v_x < 0): the l1 offset must still lie in front of the
    abduction joint, where the robot's first flexion joint is (measured: 9.7 / 11.7 mm off, against 20.3 / 22.2
    with the offset the wrong way)."""
    _, inner = mapper.solve(hand(1.4)[None])
    assert (inner.p_base_targets[0, 1:, 0] < 0).all()  # fingers 2 and 3: the targets are behind the bases
    assert (inner.error_m[0, 1:] < 0.015).all(), inner.error_m


def test_out_of_reach_is_flagged_with_the_nearest_answer(mapper) -> None:
    nominal = mapper.robot_length[0] / (mapper._reach[0] * 0.16)  # k for a 16 cm thumb chain…
    far = FiveToThree(mapper.config.model_copy(update={"scale": 3.0 * nominal}))  # …tripled: every tip beyond reach
    res = far.retarget(hand(0.2), frame="wrist")
    assert not res.converged and res.cost > 1e-4
    assert np.isfinite(res.qpos).all() and (res.qpos >= mapper.lower).all() and (res.qpos <= mapper.upper).all()


def test_sequence_is_the_stream_and_trajectory_is_refused(mapper, synthetic_sequences) -> None:
    seq = synthetic_sequences["open_close"]
    mapper.reset()
    streamed = np.array([mapper.retarget(p, frame="wrist").qpos_raw for p in seq])  # the solves, not limited
    np.testing.assert_allclose(mapper.retarget_batch(seq, frame="wrist", sequence=True).qpos, streamed, atol=1e-12)
    with pytest.raises(InvalidInput, match="trajectory"):
        mapper.retarget_batch(seq, frame="wrist", trajectory=True)
    with pytest.raises(InvalidInput, match="one hand"):
        mapper.new_session().retarget(seq, frame="wrist")
    with pytest.raises(InvalidInput, match="keypoints"):
        mapper.retarget(np.full((21, 3), np.nan), frame="wrist")
