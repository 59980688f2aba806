"""What a mapper offers beyond ``Mapper`` it declares by type (``Calibratable``, ``Blended``; its config
``HasWristFrame``, ``HasGrasp``), and the batch options it takes by ``SOLVER_OPTIONS``."""

from __future__ import annotations

import numpy as np
import pytest

from handretarget.errors import ConfigError, InvalidInput, MissingInput
from handretarget.human.state import HandState
from handretarget.retarget.capabilities import Blended, Calibratable
from handretarget.retarget.mappers import MAPPERS, load_mapper, load_mapper_config
from handretarget.sim.capabilities import HasGrasp, HasWristFrame

# config → (Calibratable, Blended, HasWristFrame, HasGrasp)
DECLARED = {
    "allegro_right": (False, False, True, False),
    "three_finger": (False, False, False, True),
    "allegro_right_joint": (False, False, False, False),
    "allegro_right_cartesian": (True, False, True, False),
    "allegro_right_hybrid": (True, True, True, False),
}


@pytest.fixture(scope="module")
def mappers() -> dict:
    return {name: load_mapper(name) for name in DECLARED}


@pytest.mark.parametrize("name", list(DECLARED))
def test_each_mapper_declares_what_it_offers(mappers, name) -> None:
    m = mappers[name]
    got = (isinstance(m, Calibratable), isinstance(m, Blended),
           isinstance(m.config, HasWristFrame), isinstance(m.config, HasGrasp))  # fmt: skip
    assert got == DECLARED[name]


@pytest.mark.parametrize("name", ["allegro_right_joint", "three_finger", "allegro_right_cartesian"])
def test_a_mapper_without_optimiser_options_refuses_one_given(mappers, name) -> None:
    m = mappers[name]
    assert not m.SOLVER_OPTIONS
    hand = HandState("right", joint_angles=np.zeros((2, 20)))
    kind = m.KIND
    with pytest.raises(InvalidInput, match=rf"^n_starts, trajectory: the {kind} mapper takes no optimiser options$"):
        m.refuse_solver_options({"trajectory": True, "n_starts": 3, "runs": None})
    m.refuse_solver_options({"trajectory": False, "n_starts": None, "runs": None})  # not given: accepted
    if name == "allegro_right_joint":
        with pytest.raises(InvalidInput, match="runs: the joint mapper takes no optimiser options"):
            m.retarget_batch(hand, runs=2)


def test_the_vector_mapper_declares_its_options_and_refuses_others(mappers, synthetic_sequences) -> None:
    r = mappers["allegro_right"]
    assert sorted(r.SOLVER_OPTIONS) == ["n_starts", "runs", "trajectory"]
    with pytest.raises(InvalidInput, match=r"^starts: the vector mapper takes n_starts, runs, trajectory$"):
        r.retarget_batch(synthetic_sequences["pinch"][:1], frame="wrist", starts=3)


def test_a_hand_state_part_is_its_array_or_a_missing_input() -> None:
    angles = np.zeros((2, 20))
    state = HandState("right", joint_angles=angles)
    assert state.array("joint_angles") is angles
    with pytest.raises(MissingInput, match="hand: this input carries no fingertip_poses, only joint_angles"):
        state.array("fingertip_poses")


def test_the_hybrid_refuses_a_joint_map_of_other_fingers_than_its_cartesian_ones() -> None:
    """The index joints (0–3) driven by the human middle finger: P_Q and P_C would blend two fingers."""
    config = load_mapper_config("allegro_right_hybrid")
    swap = {"index": "middle", "middle": "index"}

    def swapped(human: str) -> str:
        finger, joint = human.split("_", 1)
        return f"{swap.get(finger, finger)}_{joint}"

    joints = tuple(j.model_copy(update={"human": swapped(j.human)}) for j in config.joints)
    with pytest.raises(ConfigError, match=r"the joints moving link_3\.0_tip \(index\) are mapped from "
                       r"\['middle_abd', 'middle_dip', 'middle_mcp', 'middle_pip'\]"):  # fmt: skip
        MAPPERS["hybrid"](config.model_copy(update={"joints": joints}))


def test_the_cartesian_mapper_names_the_joints_moving_each_fingertip(mappers) -> None:
    """The Allegro: four joints per finger, qpos columns 0–3 the index, … 12–15 the thumb."""
    m = mappers["allegro_right_cartesian"]
    first = {"index": 0, "middle": 4, "ring": 8, "thumb": 12}
    for finger, joints in zip(m.fingers, m.tip_joints, strict=True):
        assert joints.tolist() == list(range(first[finger.human], first[finger.human] + 4))
