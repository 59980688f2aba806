"""The WebSocket: keypoint and image messages, bad messages, latest-wins dropping, per-connection state."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from starlette.testclient import WebSocketDenialResponse

from handretarget.config import load_config
from handretarget.retarget.vector import Retargeter
from handretarget.retarget.vector_config import VectorConfig
from handretarget.server.registry import RobotRegistry


def eventually(predicate, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def kp_message(hand, seq, **extra) -> dict:
    return {"type": "keypoints", "keypoints": hand.tolist(), "seq": seq, "t": seq / 30, **extra}


def test_keypoints_in_results_out(client, hand, robots):
    with client.websocket_connect("/v1/stream") as ws:
        ws.send_json(kp_message(hand, 1, frame="wrist"))
        m = ws.receive_json()
    assert m["type"] == "result" and m["seq"] == 1 and m["t"] == pytest.approx(1 / 30)
    assert m["robot"] == "allegro_right" and m["joint_names"] == robots.get("allegro_right").joint_names
    expected = robots.get("allegro_right").new_session().retarget(hand, frame="wrist")
    assert np.allclose(m["qpos"], expected.qpos, atol=1e-9) and m["converged"] is True
    assert m["dropped"] == 0 and 0 < m["server_ms"] < 5000 and "hand" not in m


def test_warm_start_is_per_connection(client, synthetic_sequences, robots):
    kp = synthetic_sequences["wave"][:12]
    session = robots.get("allegro_right").new_session()
    expected = [session.retarget(k, frame="wrist").qpos for k in kp]
    with client.websocket_connect("/v1/stream") as a, client.websocket_connect("/v1/stream") as b:
        got_a, got_b = [], []
        for i, k in enumerate(kp):  # interleaved: a shared warm start would mix the two streams
            a.send_json(kp_message(k, i, frame="wrist"))
            got_a.append(a.receive_json()["qpos"])
            b.send_json(kp_message(kp[0], i, frame="wrist"))
            got_b.append(b.receive_json()["qpos"])
    assert np.allclose(got_a, expected, atol=1e-9)
    assert np.allclose(got_b, got_b[0], atol=1e-4)  # the same hand again, warm-started from its own answer


def test_robot_per_message_and_from_the_query(client, hand):
    left = (hand * [1.0, -1.0, 1.0]).tolist()
    with client.websocket_connect("/v1/stream?robot=allegro_left") as ws:
        ws.send_json({"type": "keypoints", "keypoints": left, "frame": "wrist"})
        assert ws.receive_json()["robot"] == "allegro_left"
        ws.send_json({"type": "keypoints", "keypoints": hand.tolist(), "robot": "allegro_right", "seq": 2})
        m = ws.receive_json()
    assert m["robot"] == "allegro_right" and m["seq"] == 2


def test_binary_frames_with_and_without_a_header(client, factory, hand_jpeg, empty_jpeg):
    with client.websocket_connect("/v1/stream?mirrored=true") as ws:
        ws.send_bytes(hand_jpeg)
        first = ws.receive_json()
        ws.send_json({"type": "frame", "seq": 100, "t": 1.5})
        ws.send_bytes(empty_jpeg)
        second = ws.receive_json()
        ws.send_bytes(hand_jpeg)
        third = ws.receive_json()
    assert first["seq"] == 1 and first["hand"]["handedness"] == "right" and len(first["qpos"]) == 16
    assert second["seq"] == 100 and second["t"] == 1.5
    assert second["hand"] is None and second["reason"] == "no hand detected" and "qpos" not in second
    assert third["seq"] == 101 and third["hand"] is not None  # the header applied to one image only
    (detector,) = factory.made  # one tracking detector for the connection, closed when it ended
    assert not detector.static_image_mode and detector.mirrored and detector.calls == 3
    assert eventually(lambda: detector.closed)  # the server's side of the close runs after the client's


BAD_MESSAGES = [
    ("not json", "bad_message", None, "message: not valid JSON"),
    ('{"type": "keypoints", "keypoints": [[NaN, 0, 0]], "seq": 4}', "bad_message", 4,
     "keypoints.0.0: Input should be a valid number (JSON numbers must be finite"),
    ('{"type": "keypoints", "keypoints": [[1e999, 0, 0]]}', "bad_message", None,
     "keypoints.0.0: Input should be a valid number (JSON numbers must be finite"),
    ("[1, 2, 3]", "bad_message", None, "message: expected a JSON object with a 'type'"),
    ('{"keypoints": []}', "bad_message", None,
     "type: None is not one of ['exo', 'exo_calibrate', 'frame', 'hand', 'keypoints', 'teleop'] "
     "(or send a binary image)"),
    ('{"type": "pose", "seq": 5}', "bad_message", 5, "type: 'pose' is not one of"),
    ('{"type": "keypoints", "keypoints": [["a", 0, 0]], "seq": 6}', "bad_message", 6,
     "keypoints.0.0: Input should be a valid number"),
    ('{"type": "keypoints", "keypoints": [[0, 0, 0]], "seq": 7, "extra": 1}', "bad_message", 7,
     "extra: Unexpected keyword argument"),
    ('{"type": "keypoints", "keypoints": [[0, 0, 0]], "seq": 8}', "invalid_input", 8,
     "keypoints message: keypoints: List should have at least 21 items after validation, not 1"),
    ('{"type": "keypoints", "keypoints": HANDS, "seq": 9}', "invalid_input", 9,
     "keypoints: one hand (21, 3) per message, got (2, 21, 3)"),
    ('{"type": "keypoints", "keypoints": HAND, "seq": 10, "robot": "nope"}', "unknown_robot", 10,
     "robot: unknown config 'nope'"),
    ('{"type": "keypoints", "keypoints": HAND, "seq": 11, "frame": "camera"}', "invalid_input", 11,
     "keypoints message: frame: Input should be 'world' or 'wrist'"),
    ('{"type": "keypoints", "keypoints": ZEROS, "seq": 12}', "invalid_input", 12, "keypoints: frame 0 is degenerate"),
    ('{"type": "keypoints", "keypoints": HUGE, "seq": 13}', "invalid_input", 13,
     "keypoints message: keypoints.1.0: Input should be less than or equal to 1000"),
    ('{"type": "keypoints", "keypoints": HAND, "seq": 14, "landmarks": "pixels"}', "invalid_input", 14,
     "keypoints message: landmarks: Input should be 'world' or 'image'"),
    ('{"type": "keypoints", "keypoints": HAND, "seq": 15, "image_size": [640]}', "invalid_input", 15,
     "keypoints message: image_size: List should have at least 2 items"),
    ('{"type": "frame", "seq": "x"}', "bad_message", None, "frame message: seq: Input should be a valid integer"),
]  # fmt: skip


@pytest.mark.parametrize(("text", "code", "seq", "message"), BAD_MESSAGES)
def test_a_bad_message_gets_an_error_and_the_connection_stays(client, hand, text, code, seq, message):
    text = (
        text.replace("HANDS", json.dumps([hand.tolist()] * 2))
        .replace("HAND", json.dumps(hand.tolist()))
        .replace("ZEROS", json.dumps(np.zeros((21, 3)).tolist()))
        .replace("HUGE", json.dumps((hand * 1e6).tolist()))
    )
    with client.websocket_connect("/v1/stream") as ws:
        ws.send_text(text)
        err = ws.receive_json()
        ws.send_json(kp_message(hand, 99))
        ok = ws.receive_json()
    assert err["type"] == "error" and err["error"]["code"] == code and message in err["error"]["message"]
    assert err.get("seq") == seq
    assert ok["type"] == "result" and ok["seq"] == 99


def test_bad_images_and_oversized_messages(make_client, hand, hand_jpeg):
    client = make_client(max_body_bytes=2048)
    with client.websocket_connect("/v1/stream") as ws:
        ws.send_bytes(b"GIF89a not a jpeg")
        e1 = ws.receive_json()
        ws.send_bytes(hand_jpeg[:-40])
        e2 = ws.receive_json()
        ws.send_bytes(b"\xff\xd8\xff" + bytes(3000))
        e3 = ws.receive_json()
        ws.send_text(json.dumps({"type": "keypoints", "keypoints": hand.tolist(), "pad": "x" * 3000}))
        e4 = ws.receive_json()
        ws.send_json(kp_message(hand, 5))
        ok = ws.receive_json()
    assert [e["error"]["code"] for e in (e1, e2, e3, e4)] == [
        "invalid_image", "invalid_image", "payload_too_large", "payload_too_large"
    ]
    assert (e1["seq"], e2["seq"], e3["seq"]) == (1, 2, 3) and ok["seq"] == 5


class SlowRetargeter(Retargeter):
    """Steps a stream as usual after sleeping: a stand-in for an overloaded machine."""

    delay = 0.05

    def step(self, *args, **kwargs):
        time.sleep(self.delay)
        return super().step(*args, **kwargs)


def collect_until(ws, last_seq: int) -> list[dict]:
    answers = []
    while not answers or answers[-1].get("seq") != last_seq:
        answers.append(ws.receive_json())
    return answers


def check_latest_wins(answers: list[dict], sent: int) -> None:
    seqs = [a["seq"] for a in answers]
    assert all(a["type"] == "result" for a in answers)
    assert seqs == sorted(set(seqs)) and seqs[-1] == sent  # increasing, and the newest is always answered
    dropped = [a["dropped"] for a in answers]
    assert dropped == sorted(dropped) and dropped[-1] > 0
    assert len(answers) + dropped[-1] == sent  # every message was either answered or counted as dropped


def test_latest_wins_drops_keypoints_under_a_slow_solver(make_client, hand):
    slow = RobotRegistry(loader=lambda name: SlowRetargeter(load_config(VectorConfig, name)))
    client = make_client(robots=slow)
    with client.websocket_connect("/v1/stream") as ws:
        for seq in range(1, 41):
            ws.send_json(kp_message(hand, seq))
        answers = collect_until(ws, 40)
    check_latest_wins(answers, 40)
    assert len(answers) < 20  # 40 messages sent at once, 50 ms per solve


def test_latest_wins_drops_images_under_a_slow_detector(make_client, make_factory, hand_jpeg):
    client = make_client(detector_factory=make_factory(delay=0.05))
    with client.websocket_connect("/v1/stream") as ws:
        for _ in range(30):
            ws.send_bytes(hand_jpeg)
        answers = collect_until(ws, 30)
    check_latest_wins(answers, 30)
    assert all(a["hand"] is not None for a in answers)


def test_a_websocket_can_use_an_http_session(client, hand, factory, hand_jpeg):
    sid = client.post("/v1/sessions", json={"robot": "allegro_left"}).json()["session"]
    left = (hand * [1.0, -1.0, 1.0]).tolist()
    with client.websocket_connect(f"/v1/stream?session={sid}") as ws:
        ws.send_json({"type": "keypoints", "keypoints": left, "seq": 1, "frame": "wrist"})
        via_ws = ws.receive_json()
        ws.send_json({"type": "keypoints", "keypoints": left, "seq": 2, "robot": "allegro_right"})
        conflict = ws.receive_json()
        ws.send_bytes(hand_jpeg)
        ws.receive_json()
    assert via_ws["robot"] == "allegro_left" and conflict["error"]["code"] == "session_conflict"
    (detector,) = factory.made
    assert not detector.closed  # the session's detector outlives the connection
    client.delete(f"/v1/sessions/{sid}")
    assert detector.closed


def test_refused_before_the_handshake_with_the_error_body(client):
    for url, status, code, message in (
        ("/v1/stream?session=nope", 404, "unknown_session", "session: no live session 'nope'"),
        ("/v1/stream?robot=nope", 404, "unknown_robot", "robot: unknown config 'nope'"),
        ("/v1/stream?mirrored=maybe", 422, "invalid_input", "query: mirrored: Input should be a valid boolean"),
    ):
        with pytest.raises(WebSocketDenialResponse) as denied, client.websocket_connect(url):
            pass
        assert denied.value.status_code == status and denied.value.json()["error"]["code"] == code
        assert denied.value.json()["error"]["message"].startswith(message)


def test_an_empty_query_value_is_the_default(client, hand):
    with client.websocket_connect("/v1/stream?robot=&session=&mirrored=&unknown=1") as ws:
        ws.send_json(kp_message(hand, 1))
        assert ws.receive_json()["robot"] == "allegro_right"
