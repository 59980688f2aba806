"""Rendering and plotting a joint trajectory: real pictures, not empty files."""

import cv2
import numpy as np
import pytest

from handretarget import Retargeter
from handretarget.cli.main import main
from handretarget.sim.render import HandRenderer


@pytest.fixture(scope="module")
def robot():
    return Retargeter.load("allegro_right")


def test_rendered_hand_fills_part_of_the_image_and_moves(robot):
    closed = np.clip(robot.q_rest[0] + 1.2, robot.lower, robot.upper)
    with HandRenderer(robot.config.urdf, robot.joint_names, 160, 160) as renderer:
        open_img, closed_img = renderer.render(robot.q_rest[0]), renderer.render(closed)
    assert open_img.shape == (160, 160, 3) and open_img.dtype == np.uint8
    hand = (open_img.astype(int).sum(-1) < 600).mean()  # the background is near white, the links dark
    assert 0.05 < hand < 0.6, f"hand covers {hand:.1%} of the image"
    assert np.abs(open_img.astype(int) - closed_img.astype(int)).mean() > 5  # a fist looks different


def test_render_and_plot_commands(robot, tmp_path, read_video):
    q0, q1 = robot.q_rest[0], np.clip(robot.q_rest[0] + 1, robot.lower, robot.upper)
    qpos = q0 + np.linspace(0, 1, 6)[:, None] * (q1 - q0)
    traj = tmp_path / "traj.npz"
    np.savez(traj, qpos=qpos, joint_names=np.array(robot.joint_names))
    video, png = tmp_path / "hand.mp4", tmp_path / "plot.png"
    assert main(["render", str(traj), "-o", str(video), "--size", "128"]) == 0
    frames = read_video(video)
    assert len(frames) == 6 and frames[0].shape == (128, 128, 3)
    assert main(["plot", str(traj), "-o", str(png)]) == 0
    image = cv2.imread(str(png))
    assert image is not None and image.shape[0] > 400 and image.shape[1] > 600
