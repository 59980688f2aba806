"""The joint mapper: the linear map with its clipping and sign, the Allegro configs, every input that carries
joint angles, and the refusals."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from handretarget.config import MODELS_DIR
from handretarget.errors import ConfigError, MissingInput
from handretarget.human.exoskeleton.calibration import TRACKED, calibrate
from handretarget.human.exoskeleton.reconstruct import Reconstructor
from handretarget.human.exoskeleton.simulated import SimulatedOperator
from handretarget.human.glove import Glove, GloveCalibration
from handretarget.human.hand_model import JOINT_NAMES, HandShape, HumanHandModel
from handretarget.human.state import HandState
from handretarget.retarget.mappers import load_mapper

URDF = (MODELS_DIR / "../urdf/allegro_hand_right.urdf").resolve()
NAMES = [f"joint_{i}.0" for i in range(16)]


def write(tmp_path: Path, joints: list[dict]) -> Path:
    raw = {"name": "mine", "mapper": "joint", "urdf": str(URDF), "hand": "right", "joint_names": NAMES,
           "joints": joints}  # fmt: skip
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def angles(**values) -> HandState:
    q = np.zeros((1, 20))
    for name, v in values.items():
        q[0, JOINT_NAMES.index(name)] = v
    return HandState("right", joint_angles=q, single=True)


def test_the_linear_map_its_clipping_and_its_sign(tmp_path: Path) -> None:
    joints = [{"robot": n, "human": "index_pip"} for n in NAMES]
    joints[1] = {"robot": "joint_1.0", "human": "index_mcp", "human_range": [0.0, 1.0], "robot_range": [0.2, 1.2]}
    joints[2] = {"robot": "joint_2.0", "human": "index_mcp", "human_range": [0.0, 1.0], "robot_range": [0.2, 1.2],
                 "sign": -1}  # fmt: skip
    m = load_mapper(write(tmp_path, joints))
    for theta, forward, backward in ((0.0, 0.2, 1.2), (0.25, 0.45, 0.95), (1.0, 1.2, 0.2)):
        m.reset()  # each a first frame: the command limiter passes it as solved
        q = m.retarget(angles(index_mcp=theta)).qpos
        assert q[1] == pytest.approx(forward) and q[2] == pytest.approx(backward)
    m.reset()
    far = m.retarget(angles(index_mcp=5.0)).qpos  # beyond the human range: clipped to the URDF's limits
    assert far[1] == pytest.approx(m.upper[1]) and far[2] == pytest.approx(m.lower[2])


def test_the_allegro_maps_straight_to_straight_and_a_fist_to_its_limits() -> None:
    m = load_mapper("allegro_right_joint")
    model = HumanHandModel()
    straight = m.retarget_batch(HandState("right", joint_angles=np.zeros((1, 20)))).qpos[0]
    flexion = [1, 2, 3, 5, 6, 7, 9, 10, 11]
    np.testing.assert_allclose(straight[flexion], 0.0, atol=1e-12)
    np.testing.assert_allclose(straight[[0, 4, 8]], 0.0, atol=1e-12)  # the human abduction ranges are ±20°
    fist = m.retarget_batch(HandState("right", joint_angles=model.upper[None])).qpos[0]
    np.testing.assert_allclose(fist, m.upper, atol=1e-12)


def test_a_glove_drives_it_streamed_and_batched() -> None:
    m = load_mapper("allegro_right_joint")
    glove = Glove(GloveCalibration.load("cyberglove_18"))
    raw = np.random.default_rng(0).uniform(30, 220, (10, 18))
    batch = m.retarget_batch(glove.state(raw))
    assert batch.qpos.shape == (10, 16) and batch.converged.all()
    stream = np.array([m.new_session().retarget(glove.state(r)).qpos for r in raw])
    np.testing.assert_array_equal(stream, batch.qpos)
    np.testing.assert_array_equal(batch.qpos, m.map(glove.joint_angles(raw)[0]))


def test_the_exoskeleton_drives_it_through_its_reconstruction() -> None:
    op = SimulatedOperator(4)
    rec = Reconstructor(calibrate({d: op.sweep(d, 90.0) for d in TRACKED}))
    motion = op.motion(5)
    poses = np.stack([op.tips(d, motion[d]) for d in TRACKED], 1)
    m = load_mapper("allegro_right_joint")
    q = m.retarget_batch(rec.state(poses)).qpos
    np.testing.assert_array_equal(q, m.map(rec.joint_angles(poses).joint_angles))
    assert ((q >= m.lower) & (q <= m.upper)).all()


def test_the_left_config_turns_toward_its_own_thumb() -> None:
    right, left = load_mapper("allegro_right_joint"), load_mapper("allegro_left_joint")
    q_right = right.retarget(angles(index_abd=0.2, index_mcp=0.5)).qpos
    q_left = left.retarget(HandState("left", joint_angles=angles(index_abd=0.2, index_mcp=0.5).joint_angles,
                                     single=True)).qpos  # fmt: skip
    assert q_right[0] > 0 and q_right[1] > 0  # the right index on chain 0–3
    assert q_left[8] < 0 and q_left[9] > 0 and q_left[0] == 0  # the left index on chain 8–11, turned the other way


def test_keypoints_drive_it_through_the_fitted_hand() -> None:
    """A camera's keypoints carry no joint angles: they are fitted (handretarget.human.fit_hand) — on the parametric
    hand's own keypoints, any size, exactly its angles."""
    m = load_mapper("allegro_right_joint")
    model = HumanHandModel(HandShape(hand_length=0.17))
    q = model.lower + np.random.default_rng(1).random((20, 20)) * (model.upper - model.lower)
    np.testing.assert_allclose(m.retarget_batch(model.keypoints(q), frame="wrist").qpos, m.map(q), atol=1e-9)
    world = model.keypoints(q[0]) @ np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]]).T + 0.3  # any frame
    np.testing.assert_allclose(m.retarget(world).qpos, m.map(q[:1])[0], atol=1e-9)


def test_an_input_without_a_derivable_part_is_refused() -> None:
    tips_only = HandState("right", T_aux_tips=np.tile(np.eye(4), (1, 5, 1, 1)), single=True)
    with pytest.raises(MissingInput, match="needs joint_angles; this input carries only fingertip_poses"):
        load_mapper("allegro_right_joint").retarget(tips_only)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda j: j.pop(), r"missing \['joint_15.0'\]"),
        (lambda j: j[0].update(human="index_knuckle"), "human joint 'index_knuckle' is not one of"),
        (lambda j: j[0].update(robot_range=[0.0, 3.0]), "robot_range must lie within the URDF's limits"),
        (lambda j: j[0].update(human_range=[1.0, 0.0]), "low < high"),
    ],
    ids=["missing_joint", "unknown_human_joint", "range_outside_limits", "reversed_range"],
)
def test_bad_configs_name_the_problem(tmp_path: Path, edit, match: str) -> None:
    joints = yaml.safe_load((MODELS_DIR / "allegro_right_joint.yaml").read_text())["joints"]
    edit(joints)
    with pytest.raises(ConfigError, match=match):
        load_mapper(write(tmp_path, joints))
