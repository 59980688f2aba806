"""``/v1/exoskeleton`` (WebSocket): frames in, joint angles out (and a robot's joints, and UDP), refusals."""

import json

import numpy as np
import pytest
from starlette.testclient import WebSocketDenialResponse

from handretarget.human.exoskeleton.calibration import TRACKED, calibrate
from handretarget.human.exoskeleton.reconstruct import Reconstructor
from handretarget.human.exoskeleton.simulated import SimulatedOperator
from handretarget.teleop.udp import decode_binary


@pytest.fixture(scope="module")
def operator() -> SimulatedOperator:
    return SimulatedOperator(11)


@pytest.fixture(scope="module")
def arcs(operator) -> dict:
    return {d: operator.sweep(d, 90.0, noise_m=0.0003) for d in TRACKED}


def poses(operator, n: int) -> np.ndarray:
    motion = operator.motion(n)
    return operator.frames(motion)


def test_frames_in_joint_angles_and_robot_joints_out(make_client, arcs, operator, robots) -> None:
    client = make_client()
    cal_id = client.post("/v1/calibrations", json={"arcs": {d: a.tolist() for d, a in arcs.items()}}).json()["id"]
    frames = poses(operator, 6)
    expected = Reconstructor(calibrate(arcs)).joint_angles(frames).joint_angles
    session = robots.get("allegro_right").new_session()
    rec = Reconstructor(calibrate(arcs))
    with client.websocket_connect(f"/v1/exoskeleton?calibration={cal_id}&robot=allegro_right") as ws:
        for i, frame in enumerate(frames):
            ws.send_json({"type": "exo", "poses": frame.tolist(), "seq": i, "t": i / 100})
            reply = ws.receive_json()
            assert reply["type"] == "human_joints" and reply["seq"] == i and reply["robot"] == "allegro_right"
            np.testing.assert_allclose(reply["joint_angles"], expected[i], atol=1e-12)
            np.testing.assert_allclose(
                reply["qpos"], session.retarget(rec.state(frame), timestamp=i / 100).qpos, atol=1e-9
            )
        ws.send_json({"type": "exo", "poses": np.zeros((3, 4, 4)).tolist(), "seq": 99})
        bad = ws.receive_json()
        ws.send_json({"type": "keypoints", "keypoints": [[0.0] * 3] * 21})
        wrong = ws.receive_json()
    assert bad["type"] == "error" and bad["seq"] == 99 and "not a rigid pose" in bad["error"]["message"]
    assert wrong["error"]["code"] == "bad_message" and "takes 'exo' and 'exo_calibrate'" in wrong["error"]["message"]


def test_joint_angles_go_out_over_udp(make_client, arcs, operator, listener) -> None:
    client = make_client(udp_port=listener.getsockname()[1], udp_format="binary", udp_rate_hz=200.0)
    cal_id = client.post("/v1/calibrations", json={"arcs": {d: a.tolist() for d, a in arcs.items()}}).json()["id"]
    frame = poses(operator, 1)[0]
    with client.websocket_connect(f"/v1/exoskeleton?calibration={cal_id}&ring=rest") as ws:
        ws.send_json({"type": "exo", "poses": frame.tolist(), "seq": 7, "t": 1.5})
        reply = ws.receive_json()
        seq, t, q = decode_binary(listener.recv(4096))
    assert "qpos" not in reply and (seq, t) == (7, 1.5)  # no robot asked: no robot joints
    np.testing.assert_allclose(q, reply["joint_angles"])
    ring = reply["joint_names"].index("ring_abd")
    assert reply["joint_angles"][ring : ring + 4] == [0.0] * 4  # ?ring=rest


@pytest.mark.parametrize(
    ("query", "status", "code"),
    [("?calibration=a/b", 422, "invalid_input"), ("?calibration=nobody-0", 404, "unknown_calibration"),
     ("?calibration=x&robot=nope", 404, "unknown_robot")],
    ids=["bad_calibration_id", "unknown_calibration", "unknown_robot"],
)  # fmt: skip
def test_refused_before_the_handshake(make_client, query: str, status: int, code: str) -> None:
    client = make_client()
    with pytest.raises(WebSocketDenialResponse) as denied, client.websocket_connect(f"/v1/exoskeleton{query}"):
        pass
    assert denied.value.status_code == status and json.loads(denied.value.content)["error"]["code"] == code


def test_exo_messages_sent_to_the_hand_stream_are_pointed_to_their_route(make_client) -> None:
    with make_client().websocket_connect("/v1/stream") as ws:
        ws.send_json({"type": "exo", "poses": np.tile(np.eye(4), (3, 1, 1)).tolist(), "seq": 3})
        reply = ws.receive_json()
    assert reply["error"]["code"] == "bad_message" and "go to /v1/exoskeleton" in reply["error"]["message"]


def test_record_a_sweep_calibrate_then_stream_on_one_connection(make_client, operator) -> None:
    """Without ?calibration= the connection records; exo_calibrate fits the recorded sweep, stores it, and the
    frames after it are reconstructed through it."""
    client = make_client()
    n = 60
    sweep = np.zeros((n, 4))
    sweep[:, 1] = np.radians(np.linspace(0.0, 90.0, n))  # every finger swept at once, straight
    frames = np.stack([operator.tips(d, sweep) for d in TRACKED], 1)
    expected = calibrate({d: frames[:, k, :3, 3] for k, d in enumerate(TRACKED)}).to_json()
    motion = poses(operator, 2)
    with client.websocket_connect("/v1/exoskeleton") as ws:
        ws.send_json({"type": "exo_calibrate", "seq": 0})
        early = ws.receive_json()
        for i, frame in enumerate(frames):  # all at once: answers may be skipped, recorded frames may not
            ws.send_json({"type": "exo", "poses": frame.tolist(), "seq": i + 1})
        ws.send_json({"type": "exo_calibrate", "operator": "ada", "seq": 100})
        ws.send_json({"type": "exo", "poses": motion[0].tolist(), "seq": 101})
        answers = [ws.receive_json()]
        while answers[-1].get("seq") != 101:
            answers.append(ws.receive_json())
    assert early["type"] == "error" and "0 frames recorded" in early["error"]["message"]
    reply = answers[-1]
    assert reply["type"] == "human_joints" and reply["calibration"].startswith("ada-")
    stored = client.get(f"/v1/calibrations/{reply['calibration']}").json()  # stored, as over REST
    for d in TRACKED:  # every recorded frame went into the fit: the same calibration as from all positions
        np.testing.assert_allclose(stored["fingers"][d]["T_W_B"], expected["fingers"][d]["T_W_B"], atol=1e-12)
