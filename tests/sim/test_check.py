"""The PyBullet check environment: tracking, self-collision reports, limit margins, and the check command."""

import json

import numpy as np
import pybullet as pb
import pytest

from handretarget import Retargeter
from handretarget.cli.main import main
from handretarget.errors import InvalidInput
from handretarget.sim.check import check_trajectory
from handretarget.sim.hand import SimHand


@pytest.fixture(scope="module")
def robot():
    return Retargeter.load("allegro_right")


def _crossed(robot) -> np.ndarray:
    """Index and middle flexed at the MCP and abducted toward each other: their proximal links overlap."""
    q = robot.q_rest[0].copy()
    q[[0, 1, 4, 5]] = [-0.47, 1.2, 0.47, 1.2]
    return q


def test_in_limit_trajectory_is_tracked(robot):
    """A 3 s cosine move from rest to 30 % into every range, at 30 fps: reached within 1 mrad every frame."""
    target = robot.q_rest[0] + 0.3 * (robot.upper - robot.lower) * (robot.q_rest[0] < robot.upper)
    s = (1 - np.cos(np.linspace(0, np.pi, 90))) / 2
    traj = robot.q_rest[0] + s[:, None] * (np.clip(target, robot.lower, robot.upper) - robot.q_rest[0])
    report = check_trajectory(robot.config.urdf, robot.joint_names, traj, robot.lower, robot.upper)
    summary = report.summary()
    assert summary["frames"] == 90
    assert summary["tracking_error_rad"]["max"] < 1e-3
    assert summary["self_collision_frames"] == 0
    assert summary["limit_violation_frames"] == 0


def test_a_step_is_not_tracked_in_one_frame(robot):
    """The tracking error is real: a 1 rad jump of every flexion joint cannot be reached in 1/30 s."""
    q0 = robot.q_rest[0]
    q1 = np.clip(q0 + 1.0, robot.lower, robot.upper)
    report = check_trajectory(robot.config.urdf, robot.joint_names, np.stack([q0, q1]), robot.lower, robot.upper)
    assert report.frames[1].tracking_error > 0.1


def test_known_self_collision_names_the_pair(robot):
    with SimHand(robot.config.urdf, robot.joint_names) as hand:
        hand.reset(_crossed(robot))
        collisions = hand.self_collisions()
        hand.reset(robot.q_rest[0])
        assert hand.self_collisions() == []
    pairs = {(c.link_a, c.link_b): c.depth for c in collisions}
    assert ("link_2.0", "link_6.0") in pairs and ("link_1.0", "link_5.0") in pairs
    assert 0.01 < pairs[("link_2.0", "link_6.0")] < 0.05  # ~24 mm of overlap
    assert collisions[0].depth == max(pairs.values())  # deepest first


def test_limit_margin_is_negative_outside_the_limits(robot):
    q = robot.q_rest[0].copy()
    q[1] = robot.upper[1] + 0.05
    report = check_trajectory(robot.config.urdf, robot.joint_names, q[None], robot.lower, robot.upper)
    assert report.frames[0].limit_margin == pytest.approx(-0.05)
    assert report.summary()["limit_violation_frames"] == 1


@pytest.mark.parametrize("bad", [np.zeros((3, 15)), np.zeros((0, 16)), np.full((2, 16), np.nan)])
def test_bad_trajectories_are_refused(robot, bad):
    with pytest.raises(InvalidInput, match="qpos"):
        check_trajectory(robot.config.urdf, robot.joint_names, bad, robot.lower, robot.upper)


def test_check_command_reports_the_colliding_pair(robot, tmp_path, capsys):
    traj = np.stack([robot.q_rest[0], _crossed(robot), robot.q_rest[0]])
    path = tmp_path / "traj.npz"
    np.savez(path, qpos=traj, joint_names=np.array(robot.joint_names))
    assert main(["check", str(path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["frames"] == 3 and out["self_collision_frames"] == 1
    assert [c["frame"] for c in out["collisions"]] == [1]
    assert out["collisions"][0]["pairs"][0][:2] == ["link_2.0", "link_6.0"]


def test_check_command_refuses_other_joints(robot, tmp_path, capsys):
    path = tmp_path / "traj.npz"
    np.savez(path, qpos=np.zeros((2, 16)), joint_names=np.array([f"j{i}" for i in range(16)]))
    assert main(["check", str(path)]) == 2
    assert "do not match config" in capsys.readouterr().err


def test_contacts_with_an_object_and_their_normal_forces(robot):
    """The index closes onto a block fixed under its fingertip's path: the report names the frames that touch
    it and a normal force that the motor's torque limit bounds."""
    from handretarget.sim.objects import object_spec

    q0 = robot.q_rest[0].copy()
    q0[1:4] = 0.0
    q1 = q0.copy()
    q1[1:4] = [1.2, 1.2, 1.2]  # a full curl: blocked by the block on the way
    s = (1 - np.cos(np.linspace(0, np.pi, 45))) / 2
    qpos = q0 + s[:, None] * (q1 - q0)
    lower, upper = robot.lower, robot.upper
    block = (object_spec("building_block"), np.array([0.05, 0.045, 0.10]))  # below the straight index's tip
    report = check_trajectory(robot.config.urdf, robot.joint_names, qpos, lower, upper, robot.config.sim, [block])
    touched = report.summary()["object_contacts"]["building_block"]
    assert 0 < touched["frames"] < len(qpos)  # not at the start (straight finger), then pressing
    assert 0.0 < touched["max_normal_force_n"] < 200.0
    links = {c.link for f in report.frames for c in f.contacts["building_block"]}
    assert links and all(link.startswith(("link_1.0", "link_2.0", "link_3.0")) for link in links), links
    assert (
        "object_contacts"
        not in check_trajectory(
            robot.config.urdf, robot.joint_names, qpos[:3], lower, upper, robot.config.sim
        ).summary()
    )


@pytest.fixture
def wrist_hand(urdf_writer):
    """A forearm, a palm on a wrist joint, a thumb on two joints whose link overlaps the palm at rest: the
    contact pushes on the palm all the time, as the Shadow hand's thproximal pushes on its palm."""
    w = urdf_writer
    return w.write(
        w.link("forearm", collision=w.box((0.04, 0.04, 0.04))),
        w.link("palm", collision=w.box((0.08, 0.02, 0.06), xyz=(0.0, 0.0, 0.05)), mass=0.3),
        w.link("thumb_base", mass=0.01),
        w.link("thumb", collision=w.box((0.015, 0.015, 0.04))),
        w.joint("wrist", "forearm", "palm", xyz=(0.0, 0.0, 0.03), axis=(1, 0, 0)),
        w.joint("cmc", "palm", "thumb_base", xyz=(0.035, 0.0, 0.05)),
        w.joint("mcp", "thumb_base", "thumb", axis=(1, 0, 0)),
    )


P_FOREARM_PALM_TOP = np.array([0.0, 0.0, 0.11])  # the palm's top at rest, forearm frame


def _palm_top(hand: SimHand) -> np.ndarray:
    """(3,) the top of the palm in the forearm's (base) frame: where the wrist joint puts it."""
    p_world_base, q_world_base = pb.getBasePositionAndOrientation(hand.body, physicsClientId=hand.client)
    R_world_base = np.array(pb.getMatrixFromQuaternion(q_world_base)).reshape(3, 3)
    return R_world_base.T @ (hand.link_position("palm", [0.0, 0.0, 0.08]) - p_world_base)


def _thumb_motion(frames: int = 90) -> np.ndarray:
    s = (1 - np.cos(np.linspace(0, 2 * np.pi, frames))) / 2
    return np.stack([0.3 * s, -0.6 * s], axis=1)  # (T, 2): cmc, mcp


def test_a_held_wrist_stays_at_zero_through_the_check(wrist_hand, monkeypatch):
    """Without gravity (the check's driven copy): the thumb's push on the palm does not turn the held wrist."""
    seen = []

    class Watched(SimHand):
        def drive(self, q_cmd, steps):
            reached = super().drive(q_cmd, steps)
            seen.append(_palm_top(self))
            return reached

    monkeypatch.setattr("handretarget.sim.check.SimHand", Watched)
    q = _thumb_motion()
    report = check_trajectory(wrist_hand, ["cmc", "mcp"], q, np.full(2, -1.5), np.full(2, 1.5), held=["wrist"])
    assert len(report.frames) == len(seen) == len(q)
    assert np.abs(np.array(seen) - P_FOREARM_PALM_TOP).max() < 1e-9
    assert report.frames[0].collisions[0].link_b == "thumb"  # the push is there: the palm and thumb overlap


def test_a_held_wrist_holds_the_hand_up_under_gravity(wrist_hand):
    """The forearm level, gravity pulling the palm down about the wrist's axis, the thumb moving."""
    T_world_base = np.eye(4)
    T_world_base[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]  # the forearm's z horizontal
    T_world_base[2, 3] = 0.5
    with SimHand(wrist_hand, ["cmc", "mcp"], T_world_base=T_world_base, held=["wrist"]) as hand:
        hand.reset(np.zeros(2))
        moved = []
        for q in _thumb_motion():
            hand.drive(q, 8)
            moved.append(np.abs(_palm_top(hand) - P_FOREARM_PALM_TOP).max())
    assert max(moved) < 1e-6  # float noise of the free base; a wrist that gives way moves it by millimetres
