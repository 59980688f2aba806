"""The renderer's picture and view: shaded links on a background, meshes, the palm the camera sees."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from handretarget.config import load_config
from handretarget.human.hand_model import HumanHandModel
from handretarget.human.wrist_frame import estimate_R_world_wrist
from handretarget.retarget.vector_config import VectorConfig
from handretarget.sim.render import (
    DEFAULT_R_CAM_WRIST,
    HandRenderer,
    SideBySideWriter,
    ViewFollower,
    camera_R_wrist,
)
from tests.conftest import shared_path

REFERENCE_ALLEGRO = shared_path("reference", "allegro_hand", "allegro_hand_right.urdf")
REFERENCE_LEAP = shared_path("reference", "leap_hand", "leap_hand_right.urdf")
# The human wrist frame seen from the palm side, fingers up (x toward the camera, z up the picture), and
# from the back of the hand (turned half a turn about the fingers).
PALM_VIEW = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])
BACK_VIEW = PALM_VIEW @ Rotation.from_euler("z", 180.0, degrees=True).as_matrix()
IMAGE_SIZE = (1280, 720)


@pytest.fixture(scope="module")
def config():
    return load_config(VectorConfig, "allegro_right")


def _pixel(renderer: HandRenderer, p_base: np.ndarray) -> tuple[float, float, float]:
    """Where a base-frame point lands: (column, row, depth along the view) with the renderer's matrices."""
    V = np.array(renderer.view).reshape(4, 4).T  # PyBullet's matrices are column-major
    P = np.array(renderer.projection).reshape(4, 4).T
    clip = P @ V @ np.append(p_base, 1.0)
    x, y = clip[:2] / clip[3]
    return (x + 1) / 2 * renderer.width, (1 - y) / 2 * renderer.height, clip[3]


def _p_image(R_cam_wrist: np.ndarray, q: np.ndarray | None = None) -> np.ndarray:
    """A model right hand turned by R_cam_wrist, 0.5 m in front of the camera, as normalised landmarks."""
    model = HumanHandModel()
    p_cam = model.keypoints(model.rest_pose() if q is None else q) @ R_cam_wrist.T
    px = p_cam * 1000.0  # px per metre; MediaPipe's z is on the x scale
    return np.stack([px[:, 0] / IMAGE_SIZE[0] + 0.5, px[:, 1] / IMAGE_SIZE[1] + 0.5, px[:, 2] / IMAGE_SIZE[0]], -1)


def _angle_deg(Ra: np.ndarray, Rb: np.ndarray) -> float:
    return float(np.degrees(Rotation.from_matrix(Ra.T @ Rb).magnitude()))


def test_the_hand_stands_out_from_the_background_and_moves(config):
    with HandRenderer.from_config(config, 128, 128) as renderer:
        empty, q0 = renderer.background().astype(int), np.zeros(len(config.joint_names))
        open_img = renderer.render(q0).astype(int)
        closed_img = renderer.render(np.full_like(q0, 0.9)).astype(int)
    hand = np.abs(open_img - empty).sum(-1) > 30
    assert 0.1 < hand.mean() < 0.7, f"hand covers {hand.mean():.1%}"
    assert empty.sum(-1).min() > 600  # a light background
    moved = np.abs(open_img - closed_img).sum(-1) > 30
    assert moved.mean() > 0.05  # a fist looks different
    colours = open_img[hand]
    assert np.ptp(colours, axis=0).max() > 100  # shaded, coloured links, not one flat tone


def test_palm_side_faces_the_camera_that_sees_the_palm(config):
    """A right palm seen from the front, fingers up: thumb on the right, fingertips above the wrist, the palm's
    face nearer the camera than the back; from behind, the thumb on the left and the back nearer."""
    front, back = np.array([0.0117, 0.0, -0.05]), np.array([-0.0297, 0.0, -0.05])  # the palm box's two faces
    with HandRenderer.from_config(config, 200, 200) as renderer:
        kin = renderer.hand
        kin.reset(np.zeros(len(config.joint_names)))
        thumb, ring, wrist = (kin.link_position(n) for n in ("link_15.0_tip", "link_11.0_tip", "wrist"))
        for R, thumb_right in ((PALM_VIEW, True), (BACK_VIEW, False), (None, True)):
            renderer.look_from(R)
            (tx, _, _), (rx, ry, _), (_, wy, _) = (_pixel(renderer, p) for p in (thumb, ring, wrist))
            assert (tx > rx) == thumb_right and ry < wy
            assert (_pixel(renderer, front)[2] < _pixel(renderer, back)[2]) == thumb_right
            for p in (thumb, ring, wrist):
                x, y, _ = _pixel(renderer, p)
                assert 0 < x < 200 and 0 < y < 200  # framed


def test_camera_R_wrist_reads_the_hand_s_rotation_from_image_landmarks():
    model = HumanHandModel()
    R_model = estimate_R_world_wrist(model.keypoints(model.rest_pose())[None], "right")[0]  # ≈ I
    for seed in range(3):
        R = Rotation.random(random_state=seed).as_matrix()
        np.testing.assert_allclose(camera_R_wrist(_p_image(R), IMAGE_SIZE, "right"), R @ R_model, atol=1e-9)
    assert camera_R_wrist(np.zeros((21, 3)), IMAGE_SIZE, "right") is None  # no palm: no view


def test_view_follower_smooths_the_turn_and_holds_without_a_hand():
    follower = ViewFollower("right", fps=30.0, time_constant_s=0.3)
    assert follower.update(None, IMAGE_SIZE) is None  # the renderer's default until a hand is seen
    R0 = camera_R_wrist(_p_image(PALM_VIEW), IMAGE_SIZE, "right")
    np.testing.assert_allclose(follower.update(_p_image(PALM_VIEW), IMAGE_SIZE), R0)  # the first view at once
    turned = Rotation.from_euler("y", 60.0, degrees=True).as_matrix() @ PALM_VIEW
    R1 = camera_R_wrist(_p_image(turned), IMAGE_SIZE, "right")
    step = follower.update(_p_image(turned), IMAGE_SIZE)
    assert _angle_deg(R0, step) == pytest.approx((1 - np.exp(-1 / 9)) * 60.0, rel=1e-6)  # 1 − e^(−1/(fps·τ))
    held = follower.update(None, IMAGE_SIZE)
    np.testing.assert_allclose(held, step)
    for _ in range(60):  # 2 s
        follower.update(_p_image(turned), IMAGE_SIZE)
    assert _angle_deg(follower.R_cam_wrist, R1) < 0.1


def test_side_by_side_turns_the_robot_as_the_camera_sees_the_hand(config):
    """The writer's robot view follows the keypoints: a hand showing its back turns the robot round."""
    pytest.importorskip("cv2")
    frame = np.full((IMAGE_SIZE[1], IMAGE_SIZE[0], 3), 90, np.uint8)
    q = np.zeros(len(config.joint_names))
    with HandRenderer.from_config(config, 160, 160) as renderer:
        writer = SideBySideWriter("unused.mp4", renderer, fps=30.0, height=160)
        thumb, ring = renderer.hand.link_position("link_15.0_tip"), renderer.hand.link_position("link_11.0_tip")
        side = writer.compose(frame, None, q)
        assert side.shape == (160, 284 + 160, 3)  # 1280×720 at 160 high: 284.4, made even
        np.testing.assert_allclose(np.array(renderer.view), np.array(_view_of(renderer, DEFAULT_R_CAM_WRIST)))
        for _ in range(90):  # 3 s of a hand showing its back
            side = writer.compose(frame, _p_image(BACK_VIEW), q)
        assert _pixel(renderer, thumb)[0] < _pixel(renderer, ring)[0]
        robot = side[:, -160:].astype(int)
        assert (np.abs(robot - renderer.background()).sum(-1) > 30).mean() > 0.1
        blank = writer.compose(frame, None, None)[:, -160:]
        np.testing.assert_array_equal(blank, renderer.background())  # no command yet: an empty panel


def _view_of(renderer: HandRenderer, R: np.ndarray):
    renderer.look_from(R)
    return renderer.view


@pytest.mark.parametrize(
    ("urdf", "joints"),
    [(REFERENCE_ALLEGRO, [f"joint_{i}.0" for i in range(16)]), (REFERENCE_LEAP, [str(i) for i in range(16)])],
    ids=["allegro", "leap"],
)
def test_mesh_urdfs_render_shaded_and_move(urdf: Path, joints):
    if not urdf.is_file():
        pytest.skip(f"reference URDF absent: {urdf}")
    with HandRenderer(urdf, joints, 96, 96, supersample=1) as renderer:
        empty = renderer.background().astype(int)
        a, b = (renderer.render(np.full(16, v)).astype(int) for v in (0.0, 0.8))
        # the reference meshes carry near-black materials: painted per finger, so links read apart
        n_colours = len({tuple(v[7][:3]) for v in _visuals(renderer)})
    hand = np.abs(a - empty).sum(-1) > 30
    assert 0.1 < hand.mean() < 0.7
    assert (np.abs(a - b).sum(-1) > 30).mean() > 0.03
    assert n_colours >= 5  # palm, four fingers (and their lighter tips)


def test_a_config_s_wrist_frame_turns_the_view(config):
    """The LEAP's base frame is not its wrist frame: through its config's R_robot_human the palm view still
    shows the palm, thumb on the right, fingers up."""
    if not REFERENCE_LEAP.is_file():
        pytest.skip(f"reference URDF absent: {REFERENCE_LEAP}")
    from handretarget.robot.init_config import init_config

    leap = VectorConfig.model_validate(init_config(REFERENCE_LEAP, "right", "leap").config)
    with HandRenderer.from_config(leap, 96, 96, supersample=1) as renderer:
        kin = renderer.hand
        kin.reset(np.zeros(16))
        thumb, ring, palm = (kin.link_position(n) for n in ("thumb_tip_head", "ring_tip_head", leap.wrist_link))
        for R, thumb_right in ((PALM_VIEW, True), (BACK_VIEW, False)):
            renderer.look_from(R)
            (tx, _, _), (rx, ry, _), (_, py, _) = (_pixel(renderer, p) for p in (thumb, ring, palm))
            assert (tx > rx) == thumb_right and ry < py


def _visuals(renderer: HandRenderer):
    import pybullet as pb

    return pb.getVisualShapeData(renderer.hand.body, physicsClientId=renderer.hand.client)


def test_a_config_places_the_wrist_frame_where_it_declares_one():
    """Vector and Cartesian configs declare a wrist frame (``HasWristFrame``); a joint or five-to-three one
    does not, and the renderer falls back to the base link, unturned."""
    from handretarget.retarget.mappers import load_mapper_config
    from handretarget.robot.urdf import rpy_xyz_matrix
    from handretarget.sim.render import config_wrist_frame

    for name in ("allegro_right", "allegro_right_cartesian"):
        config = load_mapper_config(name)
        link, R = config_wrist_frame(config)
        assert link == config.wrist_link
        np.testing.assert_array_equal(R, rpy_xyz_matrix(config.R_robot_human_rpy, (0.0, 0.0, 0.0))[:3, :3].numpy())
    turned = load_mapper_config("allegro_right").model_copy(update={"R_robot_human_rpy": (0.0, 0.0, np.pi / 2)})
    np.testing.assert_allclose(config_wrist_frame(turned)[1], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    for name in ("allegro_right_joint", "three_finger"):
        assert config_wrist_frame(load_mapper_config(name)) == (None, None)
