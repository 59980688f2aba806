"""The moving base: a free hand held by a constraint under gravity, dragged where it is told."""

import numpy as np
import pytest

from handretarget import Retargeter
from handretarget.sim.hand import SimHand


@pytest.fixture(scope="module")
def robot():
    return Retargeter.load("allegro_right")


def test_base_holds_under_gravity_and_follows(robot):
    T = np.eye(4)
    T[:3, :3] = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]  # palm down
    T[:3, 3] = [0.0, 0.0, 0.3]
    with SimHand(robot.config.urdf, robot.joint_names, robot.config.sim, T_world_base=T) as hand:
        q = robot.q_rest[0]
        hand.reset(q)
        hand.drive(q, 240)
        np.testing.assert_allclose(hand.link_position("base_link"), T[:3, 3], atol=2e-3)
        for k in range(1, 31):  # 10 cm up in 1 s at 30 fps
            hand.move_base(T[:3, 3] + [0.0, 0.0, 0.1 * k / 30])
            hand.drive(q, 8)
        hand.drive(q, 120)
        np.testing.assert_allclose(hand.link_position("base_link"), T[:3, 3] + [0, 0, 0.1], atol=2e-3)


def test_fixed_base_refuses_to_move(robot):
    with SimHand(robot.config.urdf, robot.joint_names) as hand, pytest.raises(RuntimeError, match="fixed base"):
        hand.move_base(np.zeros(3))


def test_fingertip_pads_come_from_the_urdf(robot):
    with SimHand(robot.config.urdf, robot.joint_names) as hand:
        centre, radius = hand.pad("link_3.0_tip")
        np.testing.assert_allclose(centre, [0.0, 0.0, -0.012])  # urdf/make_allegro.py TIP_SPHERE_XYZ_TIP
        assert radius == pytest.approx(0.012)
        q = robot.q_rest[0].copy()
        q[1:4] = 0.0  # index straight (rolled 5° about x at its base): the pad centre 12 mm short of the tip frame
        hand.reset(q)
        tip, pad = hand.link_position("link_3.0_tip"), hand.link_position("link_3.0_tip", centre)
        assert np.linalg.norm(pad - tip) == pytest.approx(0.012)
        np.testing.assert_allclose((tip - pad) / 0.012, [0.0, np.sin(0.0873), np.cos(0.0873)], atol=1e-3)
        with pytest.raises(Exception, match="no sphere"):
            hand.pad("base_link")
