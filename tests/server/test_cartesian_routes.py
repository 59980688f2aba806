"""The Cartesian and hybrid configs by name over the service: REST keypoints, the WebSocket stream, and the
exoskeleton route (its fingertip poses in {B3} from the calibration)."""

import numpy as np
import pytest

from handretarget.human.exoskeleton.calibration import TRACKED
from handretarget.human.exoskeleton.simulated import SimulatedOperator
from handretarget.retarget.mappers import load_mapper


@pytest.mark.parametrize("robot", ["allegro_right_cartesian", "allegro_right_hybrid"])
def test_cartesian_and_hybrid_configs_serve_keypoints_and_exoskeleton_frames(client, hand, robot) -> None:
    expected = load_mapper(robot).new_session().retarget(hand, frame="wrist").qpos
    r = client.post("/v1/retarget", json={"robot": robot, "keypoints": hand.tolist(), "frame": "wrist"})
    assert r.status_code == 200, r.text
    np.testing.assert_allclose(r.json()["qpos"], expected, atol=1e-9)
    with client.websocket_connect(f"/v1/stream?robot={robot}") as ws:
        ws.send_json({"type": "keypoints", "keypoints": hand.tolist(), "frame": "wrist", "seq": 1})
        reply = ws.receive_json()
    assert reply.get("type") != "error", reply
    np.testing.assert_allclose(reply["qpos"], expected, atol=1e-9)
    op = SimulatedOperator(4)
    cal = client.post("/v1/calibrations", json={"arcs": {d: op.sweep(d, 90.0).tolist() for d in TRACKED}}).json()
    poses = op.frames(op.motion(3))
    out = client.post("/v1/exoskeleton", json={"calibration": cal["id"], "poses": poses.tolist(), "robot": robot})
    assert out.status_code == 200, out.text
    q = np.array(out.json()["qpos"])
    assert q.shape == (3, 16) and np.isfinite(q).all()
