"""The robot in the viewer's scene: link poses as PyBullet's forward kinematics, colliding links in red,
meshes from a URDF that has them, and the human keypoints placed in the wrist frame."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest
from scipy.spatial.transform import Rotation

from handretarget.errors import InvalidInput
from handretarget.human.wrist_frame import to_wrist_frame
from handretarget.retarget.mappers import load_mapper_config
from handretarget.viewer.hand_scene import COLLIDING, HandScene, _rgb255
from handretarget.viewer.human_scene import wrist_keypoints
from handretarget.viewer.viewer import Viewer
from tests.conftest import shared_path

REFERENCE_LEAP = shared_path("reference", "leap_hand", "leap_hand_right.urdf")


def _colliding_q(scene: HandScene, rng) -> np.ndarray:
    """A random command inside the limits at which some links collide."""
    hand = scene.hand
    lo, hi = (np.array([pb.getJointInfo(hand.body, j, physicsClientId=hand.client)[k] for j in hand.joint_index])
              for k in (8, 9))  # fmt: skip
    for _ in range(500):
        q = rng.uniform(lo, hi)
        hand.reset(q)
        if hand.self_collisions():
            return q
    raise AssertionError("no self-colliding command found in 500 draws")


def test_links_follow_forward_kinematics(viewer, allegro):
    scene = viewer.use(allegro)
    q = np.linspace(-0.2, 1.2, len(allegro.joint_names))
    scene.show(q)
    hand = scene.hand
    R_world_base = Rotation.from_matrix(scene.R_base_human.T)
    root = scene._root.wxyz
    np.testing.assert_allclose(Rotation.from_quat([*root[1:], root[0]]).as_matrix(), R_world_base.as_matrix(),
                               atol=1e-9)  # fmt: skip
    for link, frame in scene._frames.items():
        if link < 0:
            continue
        p, _ = pb.getLinkState(hand.body, link, computeForwardKinematics=True, physicsClientId=hand.client)[:2]
        np.testing.assert_allclose(frame.position, p, atol=1e-9)
    moved = scene._frames[max(scene._frames)].position.copy()
    scene.show(np.zeros(len(allegro.joint_names)))
    assert np.linalg.norm(scene._frames[max(scene._frames)].position - moved) > 0.01  # a fingertip moved


def test_colliding_links_are_red_and_recover(viewer, allegro):
    scene = viewer.use(allegro)
    q = _colliding_q(scene, np.random.default_rng(3))
    colliding = scene.show(q)
    assert colliding and colliding == sorted({n for c in scene.hand.self_collisions() for n in (c.link_a, c.link_b)})
    by_name = {scene.hand.link_names[link]: link for link in scene.links}
    red = tuple(_rgb255(COLLIDING))
    for name, link in by_name.items():
        want = red if name in colliding else scene.colours[link]
        assert all(tuple(s.color) == tuple(want) for s in scene._shapes[link]), name
    assert scene.show(np.zeros(len(allegro.joint_names))) == []
    assert all(tuple(s.color) == tuple(scene.colours[link]) for link in scene.links for s in scene._shapes[link])


def test_a_mesh_urdf_shows_its_meshes(viewer):
    if not REFERENCE_LEAP.is_file():
        pytest.skip(f"reference URDF absent: {REFERENCE_LEAP}")
    config = load_mapper_config("leap_right").model_copy(update={"urdf": REFERENCE_LEAP, "name": "leap_reference"})
    scene = viewer.use(config)
    meshes = [s for shapes in scene._shapes.values() for s in shapes if hasattr(s, "vertices")]
    assert len(meshes) >= 16  # every link of the reference LEAP is a mesh
    assert all(len(m.vertices) > 8 for m in meshes)


def test_keypoints_in_the_wrist_frame(synthetic_sequences):
    p_wrist = synthetic_sequences["pinch"][60]
    R = Rotation.from_euler("xyz", [0.3, -1.1, 2.0]).as_matrix()
    p_world = p_wrist @ R.T + [0.1, -0.2, 0.5]
    got = wrist_keypoints(p_world, "world", "right")
    np.testing.assert_allclose(got, to_wrist_frame(p_world[None], "right")[0], atol=1e-12)
    assert wrist_keypoints(np.zeros((21, 3)), "world", "right") is None  # no palm: nothing drawn
    assert wrist_keypoints(p_world, "image", "right") is None  # image landmarks without an image size


def test_the_viewer_binds_to_loopback_only():
    with pytest.raises(InvalidInput, match="loopback"):
        Viewer(host="0.0.0.0", port=0)
