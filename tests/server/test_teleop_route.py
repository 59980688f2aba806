"""``/v1/teleop``: commands through the predictive display and the delayed link, glove input, refusals, UDP."""

from __future__ import annotations

import json
import socket

import numpy as np
import pytest
from starlette.testclient import WebSocketDenialResponse

from handretarget.human.glove import GloveCalibration
from handretarget.server.schemas import EXAMPLE_HAND

HAND = np.asarray(EXAMPLE_HAND)  # an open right hand, wrist frame


def command(k: int, **extra) -> dict:
    return {"type": "teleop", "keypoints": HAND.tolist(), "frame": "wrist", "seq": k, "t": k / 30.0, **extra}


def test_master_at_once_slave_after_the_delay_feedback_after_both(client) -> None:
    answers = []
    with client.websocket_connect("/v1/teleop?delay_s=0.5&seed=3") as ws:
        for k in range(60):  # 2 s at 30 Hz
            ws.send_json(command(k))
            answers.append(ws.receive_json())
    assert all(a["type"] == "teleop_state" and a["robot"] == "three_finger" for a in answers)
    assert all(a["master"]["seq"] == a["seq"] for a in answers)  # the display answers each command at once
    np.testing.assert_allclose(answers[-1]["master"]["qpos"], answers[-1]["qpos"], atol=0.02)  # held: reached
    first_slave = next(k for k, a in enumerate(answers) if a["slave"] is not None)
    first_feedback = next(k for k, a in enumerate(answers) if a["feedback"] is not None)
    assert 15 <= first_slave <= 15 + 16  # 0.5 s + up to 0.5 s of jitter
    assert first_feedback >= 2 * 15 and first_feedback > first_slave
    for a in answers[first_slave:]:
        assert a["slave"]["seq"] <= a["seq"] - 15 and a["clock_s"] == pytest.approx(a["seq"] / 30.0)
    assert answers[-1]["in_flight"] >= 1


def test_glove_values_drive_it_too(client) -> None:
    open_hand = list(GloveCalibration.load("cyberglove_18").offset)  # raw values of the flat open hand
    with client.websocket_connect("/v1/teleop") as ws:
        ws.send_json({"type": "teleop", "glove": open_hand, "seq": 1, "t": 0.0})
        a = ws.receive_json()
    assert a["type"] == "teleop_state" and len(a["qpos"]) == 9
    np.testing.assert_allclose(a["qpos"], 0.0, atol=1e-6)  # flat hand: the robot hand open


def test_bad_messages_are_answered_and_the_session_goes_on(client) -> None:
    with client.websocket_connect("/v1/teleop") as ws:
        ws.send_json({"type": "teleop", "keypoints": HAND.tolist(), "glove": [0.0] * 18, "seq": 1})
        assert "exactly one of keypoints" in ws.receive_json()["error"]["message"]
        ws.send_json(command(2, t=1.0))
        assert ws.receive_json()["type"] == "teleop_state"
        ws.send_json(command(3, t=0.5))  # the clock went back
        error = ws.receive_json()
        assert error["type"] == "error" and "never go back" in error["error"]["message"] and error["seq"] == 3
        ws.send_json({"type": "keypoints", "keypoints": HAND.tolist()})
        assert "'teleop' messages" in ws.receive_json()["error"]["message"]
        ws.send_json(command(4, t=2.0, base=[0.0, 0.0, 5.0]))
        assert "base" in ws.receive_json()["error"]["message"]
        ws.send_json(command(5, t=2.0, base=[0.0, 0.0, 0.05]))
        assert ws.receive_json()["seq"] == 5
    with client.websocket_connect("/v1/stream") as ws:
        ws.send_json(command(1))
        assert "go to /v1/teleop" in ws.receive_json()["error"]["message"]


@pytest.mark.parametrize(
    ("query", "message"),
    [
        ("robot=allegro_right", "robot: 'allegro_right' is not a config with a grasp: section"),
        ("delay_s=soon", "query: delay_s: Input should be a valid number"),
        ("delay_s=nan", "query: delay_s: Input should be a finite number"),
        ("delay_s=-1", "constant_s: Input should be greater than or equal to 0"),  # DelayParams' own bound
        ("seed=1.5", "query: seed: Input should be a valid integer"),
        ("display=maybe", "query: display: Input should be a valid boolean"),
    ],
)
def test_a_bad_query_is_refused_naming_the_parameter(client, query, message) -> None:
    with pytest.raises(WebSocketDenialResponse) as denied, client.websocket_connect(f"/v1/teleop?{query}"):
        pass
    error = denied.value.json()["error"]
    assert denied.value.status_code == 422 and error["code"] == "invalid_input" and message in error["message"]


def test_without_the_display_there_is_no_master_state(client) -> None:
    with client.websocket_connect("/v1/teleop?display=false&delay_s=0.1&seed=7&robot=") as ws:
        ws.send_json(command(1))
        a = ws.receive_json()
    assert a["type"] == "teleop_state" and a["robot"] == "three_finger" and a["master"] is None


def test_messages_are_checked_by_their_schema(client) -> None:
    with client.websocket_connect("/v1/teleop") as ws:
        for message, code, text in (
            (command(1, frame="camera"), "invalid_input", "teleop message: frame: Input should be 'world' or 'wrist'"),
            (command(2, keypoints=(HAND * 1e6).tolist()), "invalid_input",
             "teleop message: keypoints.1.0: Input should be less than or equal to 1000"),
            (command(3, keypoints=HAND[:20].tolist()), "invalid_input",
             "teleop message: keypoints: List should have at least 21 items"),
            (command(4, keypoints=[HAND.tolist()] * 2), "invalid_input",
             "teleop message: keypoints.0: List should have at most 3 items"),  # one hand a message
            (command(5, glove=[True] * 18, keypoints=None), "bad_message",
             "teleop message: glove.0: Input should be a valid number"),
        ):  # fmt: skip
            ws.send_json(message)
            error = ws.receive_json()["error"]
            assert (error["code"], error["message"][: len(text)]) == (code, text)


def test_udp_output_carries_the_remote_hand_s_commands(make_client) -> None:
    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listener.bind(("127.0.0.1", 0))
    listener.settimeout(5.0)
    client = make_client(udp_port=listener.getsockname()[1], udp_rate_hz=500.0)
    try:
        with client.websocket_connect("/v1/teleop?delay_s=0.1") as ws:
            for k in range(20):
                ws.send_json(command(k))
                ws.receive_json()
            packet = json.loads(listener.recv(4096))
    finally:
        listener.close()
    assert packet["joint_names"][0] == "finger1_joint1" and len(packet["qpos"]) == 9
    assert 0 <= packet["seq"] < 20 and packet["t"] >= 0.1  # released after the uplink delay
