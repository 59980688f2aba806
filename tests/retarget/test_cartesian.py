"""The Cartesian and hybrid mappers: the auxiliary-frame chain, the calibration pose, the IK with its
orientation term, the blend, and every input that carries (or lets us derive) fingertip poses."""

from __future__ import annotations

import numpy as np
import pytest

from handretarget.config import MODELS_DIR
from handretarget.errors import ConfigError, InvalidInput, MissingInput
from handretarget.human.exoskeleton.calibration import TRACKED, calibrate
from handretarget.human.exoskeleton.reconstruct import Reconstructor
from handretarget.human.exoskeleton.simulated import SimulatedOperator
from handretarget.human.glove import Glove, GloveCalibration
from handretarget.human.hand_model import HandShape, HumanHandModel, pinch_pose
from handretarget.human.state import HandState
from handretarget.human.tip_poses import pose, tip_poses
from handretarget.retarget.cartesian import CartesianObjective
from handretarget.retarget.mappers import MAPPERS, load_mapper, load_mapper_config

ROT_Z_90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


@pytest.fixture(scope="module")
def cartesian():
    return load_mapper("allegro_right_cartesian")


@pytest.fixture(scope="module")
def hybrid():
    return load_mapper("allegro_right_hybrid")


def _with(kind: str, **objective):
    config = load_mapper_config(f"allegro_right_{kind}")
    return MAPPERS[kind](config.model_copy(update={"objective": CartesianObjective(**objective)}))


def test_the_aux_frame_chain_against_a_hand_computed_example(cartesian) -> None:
    """T'_i · ^B3 T_EE · (^REE T_EE)⁻¹ with s = 2, t = (0.01, 0.02, 0.03), R' = {B3} in the robot wrist frame
    (x_B3 = robot z, y_B3 = robot y, z_B3 = −robot x for the Allegro), ^REE R_EE = Ry(−90°)."""
    m = load_mapper("allegro_right_cartesian")
    m.scale, m.t = 2.0, np.tile([0.01, 0.02, 0.03], (4, 1))
    np.testing.assert_allclose(m.R_robot_aux, [[0, 0, -1], [0, 1, 0], [1, 0, 0]], atol=1e-12)
    tips = np.tile(pose(ROT_Z_90, np.array([0.05, 0.01, -0.02])), (1, 5, 1, 1))
    out = m.fingertip_targets(tips)[0]
    # R'·p = (−p_z, p_y, p_x) = (0.02, 0.01, 0.05); ×2 + t
    np.testing.assert_allclose(out[:, :3, 3], np.tile([0.05, 0.04, 0.13], (4, 1)), atol=1e-12)
    # R'·Rz(90°) = [[0,0,−1],[1,0,0],[0,−1,0]]; · Ry(−90°)ᵀ = Ry(90°) → [[1,0,0],[0,0,1],[0,−1,0]]
    np.testing.assert_allclose(out[:, :3, :3], np.tile([[1, 0, 0], [0, 0, 1], [0, -1, 0]], (4, 1, 1)), atol=1e-12)


def test_the_calibration_pose_lands_on_the_robot_pose(cartesian) -> None:
    """finger: every fingertip of the calibration pose on the robot's at q_cal; hand: the middle one, the
    others where s·R' puts them relative to it (so contacts between fingers survive)."""
    model = HumanHandModel()
    q = np.zeros(20)
    flat = tip_poses(model.keypoints(q)[None], q[None], "right")
    q_cal = np.clip(np.zeros((1, 16)), cartesian.lower, cartesian.upper)  # the Allegro's joint 12 starts at 0.26
    robot = cartesian.robot_fingertips(q_cal)[0, :, :3, 3]
    hand = cartesian.fingertip_targets(flat)[0, :, :3, 3]
    np.testing.assert_allclose(hand[2], robot[2], atol=1e-12)
    digits = [0, 1, 2, 3]
    relative = cartesian.scale * (flat[0, digits, :3, 3] - flat[0, 2, :3, 3]) @ cartesian.R_robot_aux.T
    np.testing.assert_allclose(hand - hand[2], relative, atol=1e-12)
    config = load_mapper_config("allegro_right_cartesian")
    per_finger = MAPPERS["cartesian"](config.model_copy(update={
        "calibration": config.calibration.model_copy(update={"compensation": "finger"})}))  # fmt: skip
    np.testing.assert_allclose(per_finger.fingertip_targets(flat)[0, :, :3, 3], robot, atol=1e-12)
    # the scale: the robot middle finger (base → tip, 147.5 mm) over the human's (88.8 mm at hand length 0.18)
    assert cartesian.scale == pytest.approx(0.1475 / 0.0888, rel=0.01)


def _reachable_state(m, q_star: np.ndarray) -> HandState:
    """Human fingertips in {B3} whose targets are exactly the robot's fingertips at q_star."""
    T_star = m.robot_fingertips(q_star[None])[0]  # (4, 4, 4), axes of the human fingertip frame
    tips = np.tile(np.eye(4), (1, 5, 1, 1))
    for f, digit in enumerate(m._digits):
        R = m.R_robot_aux.T @ T_star[f, :3, :3]
        p = m.R_robot_aux.T @ (T_star[f, :3, 3] - m.t[f]) / m.scale
        tips[0, digit] = pose(R, p)
    return HandState("right", T_aux_tips=tips, single=True)


def test_the_ik_reaches_reachable_fingertip_poses(cartesian) -> None:
    rng = np.random.default_rng(3)
    for _ in range(5):
        q_star = cartesian.lower + rng.uniform(0.2, 0.8, 16) * (cartesian.upper - cartesian.lower)
        state = _reachable_state(cartesian, q_star)
        R, P, _ = cartesian.goal(state)
        q = cartesian.retarget_batch(state).qpos
        T = cartesian.robot_fingertips(q)[0]
        assert np.linalg.norm(T[:, :3, 3] - P[0], axis=-1).max() < 1e-3
        assert np.all(np.isfinite(q)) and np.all(q >= cartesian.lower) and np.all(q <= cartesian.upper)


def test_the_orientation_term_trades_position_for_orientation() -> None:
    """On targets no posture meets exactly (the human hand at rest, from its keypoints), a larger orientation
    weight brings the distal axes closer and the positions farther."""
    model = HumanHandModel()
    kp = model.keypoints(model.rest_pose())[None]
    rows = []
    for weight in (0.0, 1e-4, 1e-2):
        m = _with("cartesian", orientation_weight=weight)
        state = m.read(kp, frame="wrist")
        R, P, _ = m.goal(state)
        T = m.robot_fingertips(m.retarget_batch(state).qpos)[0]
        distal = np.einsum("fi,fi->f", T[:, :3, 0], R[0, :, :, 0])  # the robot's distal axis · its target
        position_error = np.linalg.norm(T[:, :3, 3] - P[0], axis=-1).sum()
        rows.append((position_error, np.degrees(np.arccos(distal.clip(-1, 1))).sum()))
    position, angle = np.array(rows).T
    assert position[0] < position[1] < position[2]
    assert angle[0] > angle[1] > angle[2]


def test_every_input_reaches_both_mappers(cartesian, hybrid) -> None:
    model = HumanHandModel(HandShape(hand_length=0.17))
    keypoints = model.keypoints(model.rest_pose())
    glove = Glove(GloveCalibration.load("cyberglove_18")).state(np.full(18, 128.0))
    op = SimulatedOperator(2)
    rec = Reconstructor(calibrate({d: op.sweep(d, 90.0) for d in TRACKED}))
    motion = op.motion(3)
    exo = rec.state(op.frames(motion))
    for m in (cartesian, hybrid):
        for hand, kwargs in ((keypoints, {"frame": "wrist"}), (glove, {}), (exo, {})):
            state = m.read(hand, **kwargs)
            result = m.retarget_batch(state)
            assert result.qpos.shape == (len(state), 16) and result.converged.all()
            _, P, _ = m.goal(state)
            error = np.linalg.norm(m.robot_fingertips(result.qpos)[..., :3, 3] - P, axis=-1)
            assert error[:, 1:].max() < 0.02, (m.config.name, error)  # index, middle, ring within 2 cm
    with pytest.raises(MissingInput, match="needs fingertip_poses; this input carries only joint_angles"):
        cartesian.retarget(HandState("right", joint_angles=np.zeros((1, 20)), single=True))
    with pytest.raises(MissingInput, match="needs joint_angles, fingertip_poses|needs joint_angles"):
        hybrid.retarget(HandState("right", T_aux_tips=exo.T_aux_tips[:1], single=True))


def test_exoskeleton_tips_in_b3_are_the_measured_ones(cartesian) -> None:
    """Thumb, index, middle: the measured poses in the calibrated middle base, within the calibration's error
    of the true ones in the true base; ring and little: the parametric hand's, sized by the middle finger."""
    op = SimulatedOperator(5)
    rec = Reconstructor(calibrate({d: op.sweep(d, 90.0) for d in TRACKED}))
    motion = op.motion(20)
    state = rec.state(op.frames(motion))
    T_B3_W = np.linalg.inv(op.T_W_B["middle"])
    for k, digit in enumerate(TRACKED):
        truth = T_B3_W @ op.tips(digit, motion[digit])
        np.testing.assert_allclose(state.T_aux_tips[:, k, :3, 3], truth[:, :3, 3], atol=4e-3)
        np.testing.assert_allclose(state.T_aux_tips[:, k, :3, :3], truth[:, :3, :3], atol=0.08)
    straight = rec.state(op.frames({d: np.zeros((1, 4)) for d in TRACKED})).T_aux_tips[0]
    np.testing.assert_allclose(straight[2, :3, 3], [op.lengths["middle"].total, 0.0, 0.0], atol=2e-3)
    model = HumanHandModel()
    size = rec.calibration.fingers["middle"].lengths.total / model.segment_lengths[2].sum()
    flat = tip_poses(model.keypoints(np.zeros(20))[None], np.zeros((1, 20)), "right")[0]
    np.testing.assert_allclose(straight[3:, :3, 3], size * flat[3:, :3, 3], atol=1e-9)  # ring, little


def test_a_calibrated_mapper_lands_this_operators_calibration_pose(cartesian) -> None:
    op = SimulatedOperator(9)
    rec = Reconstructor(calibrate({d: op.sweep(d, 90.0) for d in TRACKED}))
    flat = rec.state(op.frames({d: np.zeros((1, 4)) for d in TRACKED}))
    mine = cartesian.calibrated(flat)
    robot_middle = 0.1475  # base → tip of the Allegro middle finger at q = 0
    assert mine.scale == pytest.approx(robot_middle / np.linalg.norm(flat.T_aux_tips[0, 2, :3, 3]), rel=1e-3)
    assert mine.scale == pytest.approx(robot_middle / op.lengths["middle"].total, rel=0.03)  # the operator's size
    middle = mine.fingertip_targets(flat.T_aux_tips)[0, 2, :3, 3]
    np.testing.assert_allclose(middle, cartesian.robot_fingertips(np.zeros((1, 16)))[0, 2, :3, 3], atol=1e-9)
    torch_mapper = MAPPERS["cartesian"](cartesian.config, backend="torch")
    assert torch_mapper.calibrated(flat).backend.name == "torch"
    with pytest.raises(InvalidInput, match="middle fingertip lies 1.0 mm from its base"):
        tips = flat.T_aux_tips.copy()
        tips[0, 2, :3, 3] = [0.001, 0.0, 0.0]
        cartesian.calibrated(HandState("right", T_aux_tips=tips, single=True))


@pytest.mark.parametrize("joint_when", ["apart", "close"])
def test_the_blend_is_the_continuous_cosine_in_either_direction(joint_when) -> None:
    config = load_mapper_config("allegro_right_hybrid")
    blend = config.blend.model_copy(update={"joint_when": joint_when})
    m = MAPPERS["hybrid"](config.model_copy(update={"blend": blend}))
    k = m.k_of(np.array([0.0, 0.03, 0.0375, 0.045, 0.0525, 0.06, 0.2]))
    expected = np.array([1.0, 1.0, 0.5 + 0.5 * np.cos(np.pi / 4), 0.5, 0.5 - 0.5 * np.cos(np.pi / 4), 0.0, 0.0])
    np.testing.assert_allclose(k, expected if joint_when == "close" else 1.0 - expected, atol=1e-12)


def test_the_hybrid_is_the_joint_mapping_apart_and_the_cartesian_targets_close(hybrid, cartesian) -> None:
    model = HumanHandModel()
    apart = model.keypoints(np.zeros(20))[None]  # thumb and index tips 7 cm apart: k = 1
    state = hybrid.read(apart, frame="wrist")
    assert hybrid.blend(state)[0] == 1.0
    np.testing.assert_allclose(hybrid.retarget_batch(state).qpos, hybrid.joint.map(state.joint_angles), atol=1e-6)
    close = model.keypoints(pinch_pose(model.shape.dip_coupling))[None]  # tips touching: k = 0
    state = hybrid.read(close, frame="wrist")
    assert hybrid.blend(state)[0] == 0.0
    np.testing.assert_allclose(hybrid.goal(state)[1], cartesian.goal(state)[1], atol=1e-12)


def test_a_slow_pinch_gives_a_continuous_trajectory(hybrid) -> None:
    """Thumb and index close over 300 frames (10 s at 30 Hz): k runs from 1 to 0 and no joint jumps."""
    model = HumanHandModel()
    q_h = np.linspace(0.0, 1.0, 300)[:, None] * pinch_pose(model.shape.dip_coupling)[None]
    keypoints = model.keypoints(q_h)
    session = hybrid.new_session()
    q = np.array([session.retarget(kp, frame="wrist").qpos for kp in keypoints])
    k = hybrid.blend(hybrid.read(keypoints, frame="wrist"))
    assert k[0] == 1.0 and k[-1] == 0.0 and np.all(np.diff(k) <= 1e-12)
    step = np.abs(np.diff(q, axis=0)).max(1)
    moving = (k[1:] < 1) & (k[1:] > 0)
    assert moving.sum() > 30
    assert step[moving].max() < 0.1, step[moving].max()  # rad a frame; the joint-mapped posture moves 0.003
    assert step.max() < 0.1


def test_streamed_frames_match_a_sequence(hybrid) -> None:
    model = HumanHandModel()
    keypoints = model.keypoints(np.linspace(0.0, 1.0, 20)[:, None] * model.rest_pose()[None])
    session = hybrid.new_session()
    streamed = np.array([session.retarget(kp, frame="wrist").qpos for kp in keypoints])
    np.testing.assert_allclose(hybrid.retarget_batch(keypoints, frame="wrist", sequence=True).qpos, streamed)


@pytest.mark.parametrize("side", ["right", "left"])
def test_per_finger_compensation_lands_each_side_on_its_robot(side) -> None:
    config = load_mapper_config(f"allegro_{side}_cartesian")
    m = MAPPERS["cartesian"](config.model_copy(update={
        "calibration": config.calibration.model_copy(update={"compensation": "finger"})}))  # fmt: skip
    model = HumanHandModel(HandShape(side=side))
    flat = tip_poses(model.keypoints(np.zeros(20))[None], np.zeros((1, 20)), side)
    robot = m.robot_fingertips(np.clip(np.zeros((1, 16)), m.lower, m.upper))[0, :, :3, 3]
    np.testing.assert_allclose(m.fingertip_targets(flat)[0, :, :3, 3], robot, atol=1e-12)


def test_left_configs_follow_a_left_hand_as_the_right_ones_a_right() -> None:
    for kind in ("cartesian", "hybrid"):
        right, left = load_mapper(f"allegro_right_{kind}"), load_mapper(f"allegro_left_{kind}")
        assert left.config.hand == "left" and left.config.mapper == kind
        q_h = HumanHandModel().rest_pose()
        kp_r = HumanHandModel(HandShape(side="right")).keypoints(q_h)
        kp_l = HumanHandModel(HandShape(side="left")).keypoints(q_h)
        for m, kp in ((right, kp_r), (left, kp_l)):
            state = m.read(kp[None], frame="wrist")
            _, P, _ = m.goal(state)
            T = m.robot_fingertips(m.retarget_batch(state).qpos)[0]
            err = np.linalg.norm(T[:, :3, 3] - P[0], axis=-1)
            assert err[1:].max() < 5e-3, (m.config.name, err)  # fingers; the thumb cannot reach exactly


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        ({"blend": {"r_in": 0.06, "r_out": 0.03}}, "r_in"),
        ({"fingers": [{"human": "index", "tip": "link_3.0_tip"}]}, "the middle among them"),
        ({"calibration": {"robot": [0.0] * 3}}, "calibration.robot: 16"),
        ({"fingers": [{"human": "middle", "tip": "no_such_link"}]}, "no_such_link"),
        ({"extends": [str(MODELS_DIR / "allegro_right_cartesian.yaml"), str(MODELS_DIR / "allegro_left_joint.yaml")],
          "mapper": "hybrid"}, "must follow the same human fingers"),
    ],
)
def test_bad_configs_are_refused_naming_the_field(tmp_path, edit, match) -> None:
    import yaml

    raw = {"name": "bad", "extends": [str(MODELS_DIR / "allegro_right_hybrid.yaml")], **edit}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match=match):
        load_mapper(path)


def test_extends_refuses_a_loop(tmp_path) -> None:
    (tmp_path / "a.yaml").write_text("name: a\nextends: b\n")
    (tmp_path / "b.yaml").write_text("name: b\nextends: a\n")
    with pytest.raises(ConfigError, match="leads back to itself"):
        load_mapper(tmp_path / "a.yaml")
