"""Every request carries, or lets the service derive, every part a mapper needs: keypoints give joint angles
and fingertip poses (handretarget.human.derive). What cannot be derived is refused in the Python API
(tests/retarget/test_base.py)."""

import numpy as np

from handretarget.server.registry import RobotRegistry


def test_keypoints_reach_a_mapper_of_fingertip_poses(make_client, tip_mapper, hand) -> None:
    expected = tip_mapper.new_session().retarget(hand, frame="wrist").qpos
    client = make_client(robots=RobotRegistry(names=["tips"], loader=lambda name: tip_mapper))
    r = client.post("/v1/retarget", json={"robot": "tips", "keypoints": hand.tolist(), "frame": "wrist"})
    assert r.status_code == 200, r.text
    np.testing.assert_allclose(r.json()["qpos"], expected, atol=1e-9)
    with client.websocket_connect("/v1/stream?robot=tips") as ws:
        ws.send_json({"type": "keypoints", "keypoints": hand.tolist(), "frame": "wrist", "seq": 4})
        reply = ws.receive_json()
    assert reply["type"] != "error" and reply["seq"] == 4, reply
    np.testing.assert_allclose(reply["qpos"], expected, atol=1e-9)


def test_the_joint_mapper_over_the_service(client, hand) -> None:
    """Keypoints to a joint config: its joints through the fitted hand; exoskeleton frames: the same."""
    from handretarget.human.exoskeleton.calibration import TRACKED
    from handretarget.human.exoskeleton.simulated import SimulatedOperator

    r = client.post("/v1/retarget", json={"robot": "allegro_right_joint", "keypoints": hand.tolist(), "frame": "wrist"})
    assert r.status_code == 200 and len(r.json()["qpos"]) == 16
    op = SimulatedOperator(8)
    arcs = {d: op.sweep(d, 90.0).tolist() for d in TRACKED}
    cal = client.post("/v1/calibrations", json={"arcs": arcs}).json()["id"]
    motion = op.motion(2)
    poses = np.stack([op.tips(d, motion[d]) for d in TRACKED], 1)
    out = client.post("/v1/exoskeleton", json={"calibration": cal, "poses": poses.tolist(),
                                                "robot": "allegro_right_joint"}).json()  # fmt: skip
    assert np.array(out["qpos"]).shape == (2, 16)
