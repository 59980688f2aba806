"""The keypoint boundary (validation, image → metric) and the wrist frame estimated from keypoints."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from handretarget.errors import InvalidInput
from handretarget.human.hand_model import HandShape, HumanHandModel
from handretarget.human.keypoints import REFERENCE_PALM_LENGTH, as_keypoints, image_to_metric
from handretarget.human.wrist_frame import estimate_R_world_wrist, to_wrist_frame

FINGERTIPS = [8, 12, 16, 20]


def hand_poses(side: str, n: int, seed: int) -> np.ndarray:
    """(n, 21, 3) random in-range poses of the hand model, in its wrist frame."""
    model = HumanHandModel(HandShape(side=side))
    u = np.random.default_rng(seed).uniform(size=(n, model.n_joints))
    return model.keypoints(model.lower + u * (model.upper - model.lower))


def rigid_motion(p_wrist: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(p_world, R_world_wrist): each frame turned and moved by its own random rigid motion."""
    n = p_wrist.shape[0]
    R = Rotation.random(n, random_state=seed).as_matrix()
    t = np.random.default_rng(seed).uniform(-1.0, 1.0, size=(n, 1, 3))
    return np.einsum("tij,tkj->tki", R, p_wrist) + t, R


# -- as_keypoints ------------------------------------------------------------------------------------------
def test_valid_input_shapes() -> None:
    one = np.zeros((21, 3))
    p, single = as_keypoints(one)
    assert single and p.shape == (1, 21, 3) and p.dtype == np.float64
    p, single = as_keypoints(np.zeros((4, 21, 3), dtype=np.float32).tolist())
    assert not single and p.shape == (4, 21, 3) and p.dtype == np.float64


def _with(value, frame: int = 1, keypoint: int = 7) -> np.ndarray:
    p = np.zeros((3, 21, 3))
    p[frame, keypoint, 2] = value
    return p


@pytest.mark.parametrize(
    ("bad", "match"),
    [
        (_with(np.nan), r"keypoints: 1 frame\(s\) hold NaN or inf \(first: frame 1, keypoint 7\)"),
        (_with(np.inf, frame=2, keypoint=20), r"1 frame\(s\) hold NaN or inf \(first: frame 2, keypoint 20\)"),
        (np.zeros((21, 2)), r"expected shape \(21, 3\) or \(T, 21, 3\), got \(21, 2\)"),
        (np.zeros((2, 3, 21, 3)), r"expected shape .* got \(2, 3, 21, 3\)"),
        (np.zeros(63), r"expected shape .* got \(63,\)"),
        (np.zeros((20, 3)), r"expected 21 keypoints per hand, got 20"),
        (np.zeros((5, 20, 3)), r"expected 21 keypoints per hand, got 20"),
        (np.zeros((0, 21, 3)), r"no frames"),
        ([["a", "b", "c"]] * 21, r"not a numeric array"),
        ([[0.0, 0.0], [0.0]], r"not a numeric array"),
    ],
    ids=["nan", "inf", "xy_only", "4d", "flat", "20_kp", "20_kp_batch", "empty", "strings", "ragged"],
)
def test_bad_keypoints_raise_invalid_input(bad, match: str) -> None:
    with pytest.raises(InvalidInput, match=match) as info:
        as_keypoints(bad)
    assert isinstance(info.value, ValueError)


def test_nan_count_counts_frames() -> None:
    p = np.zeros((5, 21, 3))
    p[1, 3, 0] = p[1, 4, 1] = p[3, 0, 2] = np.nan
    with pytest.raises(InvalidInput, match=r"2 frame\(s\)"):
        as_keypoints(p, name="hand")
    with pytest.raises(InvalidInput, match=r"^hand: "):
        as_keypoints(p, name="hand")


# -- image_to_metric ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("palm_length", [REFERENCE_PALM_LENGTH, 0.12])
def test_image_to_metric_scales_palm(palm_length: float) -> None:
    rng = np.random.default_rng(0)
    p_image = rng.uniform(0.2, 0.8, size=(4, 21, 3))
    p_image[..., 2] -= 0.5  # MediaPipe z is relative to the wrist, about the x scale
    size = (1280, 720)
    p = image_to_metric(p_image, size, palm_length=palm_length)
    np.testing.assert_allclose(np.linalg.norm(p[:, 9] - p[:, 0], axis=-1), palm_length, rtol=1e-13)
    # one scale per frame on pixel coordinates: x·w, y·h, z·w
    p_px = p_image * np.array([1280.0, 720.0, 1280.0])
    scale = palm_length / np.linalg.norm(p_px[:, 9] - p_px[:, 0], axis=-1)
    np.testing.assert_allclose(p, p_px * scale[:, None, None], rtol=1e-13)
    assert len(np.unique(np.round(scale, 12))) == 4  # really per frame


def test_image_to_metric_errors() -> None:
    p = np.random.default_rng(1).uniform(size=(1, 21, 3))
    with pytest.raises(InvalidInput, match="image_size: width and height must be positive"):
        image_to_metric(p, (0, 720))
    p[:, 9] = p[:, 0]
    with pytest.raises(InvalidInput, match="wrist and middle MCP coincide"):
        image_to_metric(p, (640, 480))


# -- wrist frame -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("side", ["right", "left"])
def test_wrist_frame_undoes_rigid_motion(side: str) -> None:
    p_wrist = hand_poses(side, 50, seed=2)
    p_world, R_world_wrist = rigid_motion(p_wrist, seed=3)
    np.testing.assert_allclose(to_wrist_frame(p_world, side), p_wrist, atol=1e-9)
    np.testing.assert_allclose(estimate_R_world_wrist(p_world, side), R_world_wrist, atol=1e-9)


@pytest.mark.parametrize("side", ["right", "left"])
def test_wrist_frame_axes_convention(side: str) -> None:
    """Any noisy hand: 9 exactly on +z; index MCP on +y (right) or −y (left); curled tips on +x."""
    rng = np.random.default_rng(4)
    model = HumanHandModel(HandShape(side=side))
    q = np.tile(model.rest_pose(), (20, 1))
    p_wrist = model.keypoints(q) + rng.normal(0.0, 0.002, size=(20, 21, 3))
    p_world, _ = rigid_motion(p_wrist, seed=5)
    p = to_wrist_frame(p_world, side)
    np.testing.assert_allclose(p[:, 0], 0.0, atol=1e-15)
    np.testing.assert_allclose(p[:, 9, :2], 0.0, atol=1e-14)
    assert (p[:, 9, 2] > 0.08).all()
    sign = 1.0 if side == "right" else -1.0
    assert (sign * p[:, 5, 1] > 0.015).all() and (sign * p[:, 17, 1] < -0.02).all()
    assert (p[:, FINGERTIPS, 0] > 0.01).all()  # rest pose: curled fingertips lie on the palm side
    R = estimate_R_world_wrist(p_world, side)
    np.testing.assert_allclose(np.swapaxes(R, 1, 2) @ R, np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)


@pytest.mark.parametrize("side", ["right", "left"])
def test_the_palm_plane_is_the_wrist_index_and_middle_mcps(side: str) -> None:
    """dex-retargeting's plane (the shared recording's frame): the ring and little MCPs do not tilt it."""
    p_wrist = hand_poses(side, 10, seed=9)
    p_wrist[:, [13, 17], 0] += 0.01  # ring and little MCPs 1 cm out of the wrist–index–middle plane
    p_world, _ = rigid_motion(p_wrist, seed=10)
    p = to_wrist_frame(p_world, side)
    np.testing.assert_allclose(p[:, [5, 9], 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(p[:, [13, 17], 0], 0.01, atol=1e-9)


def test_mirrored_right_hand_is_a_left_hand() -> None:
    """Negating x of a right hand's world points gives a left hand: its frame returns the left hand model."""
    right, left = hand_poses("right", 10, seed=6), hand_poses("left", 10, seed=6)  # the same joint angles
    p_world, _ = rigid_motion(right, seed=7)
    np.testing.assert_allclose(to_wrist_frame(p_world * [-1.0, 1.0, 1.0], "left"), left, atol=1e-9)


@pytest.mark.parametrize("side", ["right", "left"])
def test_degenerate_hands_raise(side: str) -> None:
    ok = hand_poses(side, 3, seed=8)
    same = ok.copy()
    same[1] = 0.3  # all 21 points equal
    with pytest.raises(InvalidInput, match=r"frame 1 is degenerate"):
        to_wrist_frame(same, side)
    collinear = ok.copy()
    collinear[2, [5, 17]] = collinear[2, 9] * [[0.5], [1.5]]  # index and little MCPs on the wrist–middle line
    with pytest.raises(InvalidInput, match=r"frame 2 is degenerate.*palm plane"):
        to_wrist_frame(collinear, side)
