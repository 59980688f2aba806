"""The parametric hand: frame convention, anthropometry, mirroring, sequences and the committed fixture."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from handretarget.errors import RetargetError
from handretarget.human.hand_model import (
    JOINT_NAMES,
    POSE_KINDS,
    SEGMENT_RATIOS,
    TIP_KEYPOINTS,
    HandShape,
    HumanHandModel,
    pose_sequence,
)

REPO_ROOT = Path(__file__).resolve().parents[2]
RECORDING = REPO_ROOT / ".." / "shared" / "fixtures" / "human_hand_right_wrist_frame.npz"
FIXTURE = REPO_ROOT / "fixtures" / "synthetic_sequences.npz"
MCP_KEYPOINTS = [5, 9, 13, 17]
BASE_KEYPOINTS = [1, 5, 9, 13, 17]
DEG = np.pi / 180.0


@pytest.fixture
def model() -> HumanHandModel:
    return HumanHandModel()


def random_q(model: HumanHandModel, shape: tuple[int, ...], seed: int = 0) -> np.ndarray:
    """Uniform joint angles inside the ranges, DIPs left free so every joint is exercised."""
    u = np.random.default_rng(seed).uniform(size=(*shape, model.n_joints))
    return model.lower + u * (model.upper - model.lower)


def test_joint_names_and_ranges(model: HumanHandModel) -> None:
    assert model.n_joints == len(JOINT_NAMES) == len(set(JOINT_NAMES)) == 20
    assert JOINT_NAMES[:4] == ("thumb_cmc_abd", "thumb_cmc_flex", "thumb_mcp", "thumb_ip")
    assert JOINT_NAMES[4:8] == ("index_abd", "index_mcp", "index_pip", "index_dip")
    i = JOINT_NAMES.index
    upper = model.upper[[i("index_mcp"), i("ring_pip"), i("little_dip")]]
    np.testing.assert_allclose(upper, [90 * DEG, 110 * DEG, 80 * DEG])
    np.testing.assert_allclose(model.lower[[i("middle_abd"), i("middle_mcp")]], [-20 * DEG, 0.0])
    assert np.all(model.lower < model.upper)


def test_zero_pose_fingers_straight_along_z(model: HumanHandModel) -> None:
    p_wrist_kp = model.keypoints(np.zeros(20))
    p_wrist_digits = p_wrist_kp[1:].reshape(5, 4, 3)  # thumb..little, base → tip
    base_to_tip = p_wrist_digits[:, -1] - p_wrist_digits[:, 0]
    # Straight: base → tip spans exactly the sum of the segments (any bend would shorten it).
    span = np.linalg.norm(base_to_tip, axis=-1)
    np.testing.assert_allclose(span, model.segment_lengths.sum(-1), rtol=1e-12)
    fingers = base_to_tip[1:] / np.linalg.norm(base_to_tip[1:], axis=-1, keepdims=True)
    assert np.all(fingers[:, 2] > np.cos(25 * DEG))  # roughly +z ...
    np.testing.assert_allclose(fingers[:, 0], 0.0, atol=1e-15)  # ... and in the palm plane
    # hand_length is wrist → middle fingertip with the finger straight.
    np.testing.assert_allclose(p_wrist_kp[12], [0.0, 0.0, 0.18], atol=1e-15)


def test_segment_lengths_are_the_cited_ratios() -> None:
    model = HumanHandModel(HandShape(hand_length=0.2))
    index_mm = np.array([39.8, 22.4, 15.8 + 3.8])  # B&K index phalanges, distal with pulp
    np.testing.assert_allclose(model.segment_lengths[1], index_mm / 187.0 * 0.2, rtol=1e-12)
    p_wrist_kp = model.keypoints(model.rest_pose())
    bones = np.linalg.norm(np.diff(p_wrist_kp[1:].reshape(5, 4, 3), axis=1), axis=-1)  # (5, 3) from FK
    np.testing.assert_allclose(bones, SEGMENT_RATIOS * 0.2, rtol=1e-12)


def test_keypoints_scale_with_hand_length() -> None:
    q = random_q(HumanHandModel(), (3,), seed=1)
    small = HumanHandModel(HandShape(hand_length=0.15)).keypoints(q)
    large = HumanHandModel(HandShape(hand_length=0.21)).keypoints(q)
    np.testing.assert_allclose(large, small * 0.21 / 0.15, atol=1e-15)


@pytest.mark.parametrize("finger", [1, 2, 3, 4])
def test_flexion_moves_finger_tips_toward_plus_x(model: HumanHandModel, finger: int) -> None:
    # With only the MCP flexed by theta, the straight finger tilts into +x: tip x = L sin(theta).
    theta = 30 * DEG
    q = np.zeros(20)
    q[4 * finger + 1] = theta
    p_wrist_tip = model.keypoints(q)[TIP_KEYPOINTS[finger]]
    assert p_wrist_tip[0] == pytest.approx(model.segment_lengths[finger].sum() * np.sin(theta), rel=1e-12)
    # PIP flexion adds more +x on top.
    q[4 * finger + 2] = theta
    assert model.keypoints(q)[TIP_KEYPOINTS[finger], 0] > p_wrist_tip[0] + 0.005


@pytest.mark.parametrize("finger", [1, 2, 3, 4])
def test_positive_abduction_turns_finger_toward_thumb_side(model: HumanHandModel, finger: int) -> None:
    # A straight finger turned about the palm normal: its tip moves on a circle in the palm plane.
    q = np.zeros(20)
    q[4 * finger] = 10 * DEG
    tip, base = model.keypoints(q)[TIP_KEYPOINTS[finger]], model.p_wrist_bases[finger]
    splay = np.arctan2(*(model.keypoints(np.zeros(20))[TIP_KEYPOINTS[finger]] - base)[1:])
    expected_y = base[1] + model.segment_lengths[finger].sum() * np.sin(splay + 10 * DEG)
    assert tip[1] == pytest.approx(expected_y, rel=1e-12)
    assert tip[0] == pytest.approx(0.0, abs=1e-15)


def test_thumb_abduction_lifts_it_out_of_the_palm(model: HumanHandModel) -> None:
    q = np.zeros(20)
    q[0] = 30 * DEG
    assert model.keypoints(q)[4, 0] > model.keypoints(np.zeros(20))[4, 0] + 0.02


def test_thumb_flexion_moves_tip_toward_palm_and_little_finger(model: HumanHandModel) -> None:
    open_tip = model.keypoints(np.zeros(20))[4]
    q = np.zeros(20)
    q[1:4] = 30 * DEG  # CMC flexion, MCP, IP
    flexed_tip = model.keypoints(q)[4]
    assert flexed_tip[0] > open_tip[0] + 0.02  # palmar
    assert flexed_tip[1] < open_tip[1] - 0.02  # toward the ulnar side (−y for a right hand)


def test_left_hand_is_exact_mirror_of_right() -> None:
    right = HumanHandModel(HandShape(side="right"))
    left = HumanHandModel(HandShape(side="left"))
    q = random_q(right, (4, 3), seed=2)
    p_right, p_left = right.keypoints(q), left.keypoints(q)
    assert np.max(np.abs(p_left - p_right * [1.0, -1.0, 1.0])) < 1e-12
    assert np.all(p_left[..., 5, 1] < 0)  # index on −y for a left hand
    T_right, T_left = right.fingertip_poses(q), left.fingertip_poses(q)
    S = np.diag([1.0, -1.0, 1.0])
    np.testing.assert_allclose(T_left[..., :3, :3], S @ T_right[..., :3, :3] @ S, atol=1e-15)
    np.testing.assert_allclose(np.linalg.det(T_left[..., :3, :3]), 1.0, atol=1e-12)


def test_clip_respects_ranges(model: HumanHandModel) -> None:
    q = np.random.default_rng(3).uniform(-4.0, 4.0, size=(50, 20))
    q_clipped = model.clip(q)
    assert np.all(q_clipped >= model.lower) and np.all(q_clipped <= model.upper)
    inside = (q >= model.lower) & (q <= model.upper)
    above = q > model.upper
    np.testing.assert_array_equal(q_clipped[inside], q[inside])
    np.testing.assert_array_equal(q_clipped[above], np.broadcast_to(model.upper, q.shape)[above])
    assert inside.any() and above.any() and (q < model.lower).any()


def test_couple_sets_dips_from_pips() -> None:
    q = random_q(HumanHandModel(), (2,), seed=4)
    for ratio in (2.0 / 3.0, 0.5):
        coupled = HumanHandModel(HandShape(dip_coupling=ratio)).couple(q)
        for finger in ("index", "middle", "ring", "little"):
            pip, dip = JOINT_NAMES.index(f"{finger}_pip"), JOINT_NAMES.index(f"{finger}_dip")
            np.testing.assert_allclose(coupled[:, dip], ratio * q[:, pip], rtol=1e-15)
        np.testing.assert_array_equal(coupled[:, :4], q[:, :4])  # the thumb IP stays free
    assert HumanHandModel().couple(q) is not q


@pytest.mark.parametrize("side", ["right", "left"])
def test_wrist_at_origin_and_middle_mcp_on_z_for_any_pose(side: str) -> None:
    model = HumanHandModel(HandShape(side=side))
    p_wrist_kp = model.keypoints(random_q(model, (100,), seed=5))
    np.testing.assert_array_equal(p_wrist_kp[:, 0], 0.0)
    np.testing.assert_allclose(p_wrist_kp[:, 9, :2], 0.0, atol=1e-15)
    assert np.all(p_wrist_kp[:, 9, 2] > 0.08)


def test_palm_normal_agrees_for_both_frame_definitions(model: HumanHandModel) -> None:
    # Index and little MCP at equal x: the normal from the index–little line (app/human/wrist_frame.py) and
    # from the wrist–index–middle plane (the reference recording) are then both +x.
    p = model.keypoints(model.rest_pose())
    for across in (p[5] - p[17], p[5] - p[0]):
        x = np.cross(across, p[9])
        np.testing.assert_allclose(x / np.linalg.norm(x), [1.0, 0.0, 0.0], atol=1e-15)


def test_batched_keypoints_equal_one_at_a_time(model: HumanHandModel) -> None:
    q = random_q(model, (2, 3), seed=6)
    batched = model.keypoints(q)
    assert batched.shape == (2, 3, 21, 3)
    for idx in np.ndindex(2, 3):
        np.testing.assert_allclose(batched[idx], model.keypoints(q[idx]), atol=1e-15)


@pytest.mark.parametrize("side", ["right", "left"])
def test_fingertip_poses_match_keypoints(side: str) -> None:
    model = HumanHandModel(HandShape(side=side))
    q = random_q(model, (7,), seed=7)
    T_wrist_tip = model.fingertip_poses(q)
    p_wrist_kp = model.keypoints(q)
    assert T_wrist_tip.shape == (7, 5, 4, 4)
    np.testing.assert_allclose(T_wrist_tip[..., :3, 3], p_wrist_kp[:, TIP_KEYPOINTS], atol=1e-15)
    R = T_wrist_tip[..., :3, :3]
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    # z of the tip frame runs along the last segment (DIP/IP → tip).
    d = p_wrist_kp[:, TIP_KEYPOINTS] - p_wrist_kp[:, np.array(TIP_KEYPOINTS) - 1]
    np.testing.assert_allclose(R[..., :, 2], d / np.linalg.norm(d, axis=-1, keepdims=True), atol=1e-12)
    np.testing.assert_array_equal(T_wrist_tip[..., 3, :], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (7, 5, 4)))


def test_rest_pose_mcps_near_real_recording(model: HumanHandModel) -> None:
    if not RECORDING.exists():
        pytest.skip(f"reference recording absent: {RECORDING}")
    p_wrist_real = np.load(RECORDING)["keypoints"][0]
    p_wrist_kp = model.keypoints(model.rest_pose())
    err = np.linalg.norm(p_wrist_kp[BASE_KEYPOINTS] - p_wrist_real[BASE_KEYPOINTS], axis=-1)
    assert np.all(err[1:] < 0.02), f"MCP errors (m): {err[1:]}"
    assert err[0] < 0.02, f"thumb CMC error (m): {err[0]}"


def test_rest_pose_is_slightly_flexed_and_in_range(model: HumanHandModel) -> None:
    q = model.rest_pose()
    assert q.shape == (20,)
    np.testing.assert_array_equal(model.clip(q), q)
    flex = q[4:].reshape(4, 4)[:, 1:]  # finger MCP, PIP, DIP
    assert np.all(flex > 5 * DEG) and np.all(flex < 45 * DEG)


@pytest.mark.parametrize("side", ["right", "left"])
def test_pinch_closes_thumb_index_gap(side: str) -> None:
    p_wrist_kp = pose_sequence("pinch", 120, shape=HandShape(side=side))
    gap = np.linalg.norm(p_wrist_kp[:, 4] - p_wrist_kp[:, 8], axis=-1)
    assert gap[59] < 0.005 and gap[60] < 0.005
    assert gap[0] > 0.05 and gap[-1] > 0.05  # it starts and ends open
    assert np.argmin(gap) in (59, 60)


def test_pinch_with_noise_and_other_size() -> None:
    p_wrist_kp = pose_sequence("pinch", 61, shape=HandShape(hand_length=0.16), seed=3, noise=0.0005)
    assert np.linalg.norm(p_wrist_kp[30, 4] - p_wrist_kp[30, 8]) < 0.005


def test_open_close_reaches_a_fist_smoothly(model: HumanHandModel) -> None:
    p_wrist_kp = pose_sequence("open_close", 121)
    np.testing.assert_allclose(p_wrist_kp[0], p_wrist_kp[-1], atol=1e-15)
    # Open: fingertips far beyond their MCPs; fist (middle frame): tips curled back below the MCPs.
    tips, mcps = p_wrist_kp[:, [8, 12, 16, 20]], p_wrist_kp[:, MCP_KEYPOINTS]
    assert np.all(tips[0, :, 2] > mcps[0, :, 2] + 0.05)
    assert np.all(tips[60, :, 2] < mcps[60, :, 2])
    # Cosine easing: the motion starts and stops at rest, so the first step is far smaller than a middle one.
    step = np.linalg.norm(np.diff(p_wrist_kp[:, 12], axis=0), axis=-1)
    assert step[0] < 0.05 * step[30]


def test_wave_has_phase_offsets() -> None:
    p_wrist_kp = pose_sequence("wave", 120)
    curl = -p_wrist_kp[:, [8, 12, 16, 20], 2]  # higher = more curled
    peaks = np.argmax(curl[:60], axis=0)  # first cycle
    assert np.all(np.diff(peaks) > 0), f"index must lead, little trail: {peaks}"
    np.testing.assert_array_equal(p_wrist_kp[:, 1:5], np.broadcast_to(p_wrist_kp[0, 1:5], (120, 4, 3)))


def test_noise_is_seeded() -> None:
    clean = pose_sequence("wave", 30)
    a = pose_sequence("wave", 30, seed=1, noise=0.001)
    np.testing.assert_array_equal(a, pose_sequence("wave", 30, seed=1, noise=0.001))
    assert not np.array_equal(a, pose_sequence("wave", 30, seed=2, noise=0.001))
    assert np.std(a - clean) == pytest.approx(0.001, rel=0.1)


@pytest.mark.parametrize(
    ("q", "match"),
    [
        (np.zeros(19), "last dimension must be 20"),
        (np.zeros((3, 21)), "last dimension must be 20"),
        (0.0, "last dimension must be 20"),
        (np.full(20, np.nan), "non-finite"),
        (np.r_[np.zeros(19), np.inf], "non-finite"),
        (["a"] * 20, "not a numeric array"),
    ],
)
def test_bad_joint_input_raises(model: HumanHandModel, q, match: str) -> None:
    for method in (model.keypoints, model.fingertip_poses, model.clip, model.couple):
        with pytest.raises(ValueError, match=match):
            method(q)


def test_bad_sequence_and_shape_input_raises() -> None:
    with pytest.raises(ValueError, match="valid kinds: open_close, pinch, wave"):
        pose_sequence("salute", 10)
    with pytest.raises(ValueError, match="n_frames"):
        pose_sequence("wave", 1)
    with pytest.raises(ValueError, match="noise"):
        pose_sequence("wave", 10, noise=-1.0)
    with pytest.raises(ValueError, match="hand_length"):
        HandShape(hand_length=0.0)
    with pytest.raises(ValueError, match="side"):
        HandShape(side="up")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="dip_coupling"):
        HandShape(dip_coupling=float("nan"))
    with pytest.raises(ValueError, match="hand_length"):
        HandShape(hand_length="0.18")  # type: ignore[arg-type]


def test_unreachable_pinch_is_reported_not_swallowed() -> None:
    # Without DIP flexion the index tip lies beyond the thumb's reach in the nominal pinch.
    with pytest.raises(RetargetError, match="pinch"):
        pose_sequence("pinch", 10, shape=HandShape(dip_coupling=0.0))


def test_committed_fixture_equals_regeneration() -> None:
    script = REPO_ROOT / "fixtures" / "make_fixtures.py"
    spec = importlib.util.spec_from_file_location("make_fixtures", script)
    make_fixtures = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_fixtures)
    fresh = make_fixtures.build_sequences()
    with np.load(FIXTURE) as committed:
        assert sorted(committed.files) == sorted([*POSE_KINDS, "fps"])
        assert int(committed["fps"]) == 30
        for kind in POSE_KINDS:
            assert committed[kind].shape == (120, 21, 3) and committed[kind].dtype == np.float64
            assert np.allclose(committed[kind], fresh[kind], rtol=0.0, atol=1e-12), kind
