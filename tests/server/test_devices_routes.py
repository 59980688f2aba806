"""Input devices on the service: ``GET /v1/devices`` lists them with their fields, and a reading reaches a
robot through ``POST /v1/hand``, the WebSocket's ``hand`` message and ``/v1/teleop``, each answering what the
library's stream answers for the same readings, and each refusing a bad reading naming the field."""

from __future__ import annotations

import numpy as np

from handretarget.human.devices import DEVICES, open_device
from handretarget.human.glove import Glove, GloveCalibration
from handretarget.human.hand_model import HandShape, HumanHandModel
from handretarget.stream import Stream

ROBOT = "allegro_right_joint"


def _glove_values(frames: int) -> list[list[float]]:
    glove = Glove(GloveCalibration.load("cyberglove_18"), HumanHandModel(HandShape(side="right")))
    q = np.zeros((frames, 20))
    q[:, 5:8] = np.linspace(0.0, 1.0, frames)[:, None] * [0.8, 1.2, 0.6]
    return glove.raw_from_angles(q).tolist()


def _streamed(robots, values: list[list[float]]) -> np.ndarray:
    stream = Stream(robots.get)
    return np.stack([stream.read(ROBOT, "glove", {"values": v}, t=k / 30).qpos for k, v in enumerate(values)])


def test_the_devices_are_listed_with_the_fields_of_a_reading(client):
    devices = client.get("/v1/devices").json()["devices"]
    assert sorted(devices) == sorted(DEVICES)
    values = devices["glove"]["properties"]["values"]
    assert (values["minItems"], values["maxItems"]) == (18, 18)


def test_post_hand_answers_what_the_library_answers(client, robots):
    values = _glove_values(6)
    cold = client.post("/v1/hand", json={"robot": ROBOT, "device": "glove", "reading": {"values": values[3]}})
    assert cold.status_code == 200, cold.text
    reading = open_device("glove", "right").read({"values": values[3]})
    expected = robots.get(ROBOT).retarget_batch(reading.hand, frame="wrist").qpos[0]
    assert np.array(cold.json()["qpos"]).tobytes() == expected.tobytes()
    sid = client.post("/v1/sessions", json={"robot": ROBOT}).json()["session"]
    warm = [client.post("/v1/hand", json={"session": sid, "device": "glove", "reading": {"values": v},
                                          "t": k / 30}).json()["qpos"] for k, v in enumerate(values)]  # fmt: skip
    assert np.array(warm).tobytes() == _streamed(robots, values).tobytes()


def test_the_websocket_takes_any_device_and_answers_as_the_library(client, robots):
    values = _glove_values(5)
    with client.websocket_connect(f"/v1/stream?robot={ROBOT}") as ws:
        answers = []
        for k, v in enumerate(values):
            ws.send_json({"type": "hand", "device": "glove", "reading": {"values": v}, "t": k / 30, "seq": k})
            answers.append(ws.receive_json())
        assert [a["seq"] for a in answers] == list(range(5))
        assert np.array([a["qpos"] for a in answers]).tobytes() == _streamed(robots, values).tobytes()
        ws.send_json({"type": "hand", "device": "glove", "reading": {"values": [1.0] * 17}, "seq": 9})
        error = ws.receive_json()
        assert error["type"] == "error" and error["seq"] == 9 and "glove reading: values" in error["error"]["message"]
        ws.send_json({"type": "hand", "device": "sonar", "reading": {}, "seq": 10})
        assert "'sonar' is not one of" in ws.receive_json()["error"]["message"]
        ws.send_json({"type": "hand", "device": "glove", "reading": {"values": values[0]}, "seq": 11})
        assert ws.receive_json()["seq"] == 11  # the connection goes on


def test_rest_refuses_a_bad_reading_or_device_with_422(client):
    bad = client.post("/v1/hand", json={"robot": ROBOT, "device": "glove", "reading": {"values": "x"}})
    assert bad.status_code == 422 and "glove reading: values" in bad.json()["error"]["message"]
    unknown = client.post("/v1/hand", json={"robot": ROBOT, "device": "sonar", "reading": {}})
    assert unknown.status_code == 422 and "is not one of" in unknown.json()["error"]["message"]


def test_teleop_takes_a_device_reading_as_it_takes_the_glove_field(client):
    values = _glove_values(3)
    got = {}
    for how in ("glove", "device"):
        with client.websocket_connect("/v1/teleop?delay_s=0.05&display=false") as ws:
            for k, v in enumerate(values):
                body = {"glove": v} if how == "glove" else {"device": "glove", "reading": {"values": v}}
                ws.send_json({"type": "teleop", "seq": k, "t": k / 30, **body})
                got.setdefault(how, []).append(ws.receive_json()["qpos"])
    assert np.array(got["glove"]).tobytes() == np.array(got["device"]).tobytes()
    with client.websocket_connect("/v1/teleop?display=false") as ws:
        both = {"glove": values[0], "device": "glove", "reading": {"values": values[0]}}
        ws.send_json({"type": "teleop", "seq": 1, **both})
        assert "exactly one of" in ws.receive_json()["error"]["message"]


def test_a_device_file_the_service_has_never_seen_reaches_every_route(client, robots, monkeypatch):
    """What a new file in handretarget/human/devices does (registered by its kind): every route takes it."""
    from tests.human.test_devices import Sliders

    monkeypatch.setitem(DEVICES, "sliders", Sliders)
    assert "sliders" in client.get("/v1/devices").json()["devices"]
    rest = client.post("/v1/hand", json={"robot": ROBOT, "device": "sliders", "reading": {"flex": 0.4}})
    assert rest.status_code == 200, rest.text
    with client.websocket_connect(f"/v1/stream?robot={ROBOT}") as ws:
        ws.send_json({"type": "hand", "device": "sliders", "reading": {"flex": 0.4}, "seq": 1})
        streamed = ws.receive_json()
    with client.websocket_connect("/v1/teleop?display=false") as ws:
        ws.send_json({"type": "teleop", "device": "sliders", "reading": {"flex": 0.4}, "seq": 1})
        assert ws.receive_json()["type"] == "teleop_state"
    expected = Stream(robots.get).read(ROBOT, "sliders", {"flex": 0.4}).qpos
    assert np.array(streamed["qpos"]).tobytes() == expected.tobytes() and np.ptp(expected) > 0.1


def test_teleop_on_a_session_solves_as_unbound_whatever_the_session_s_own_filter(client):
    """The session is recorded into; the link's hand keeps the config's filter and warm start."""
    values = _glove_values(4)
    sid = client.post("/v1/sessions", json={"robot": "three_finger", "warm_start": False,
                                            "filter": {"kind": "none"}}).json()["session"]  # fmt: skip
    got = {}
    for query in ("", f"&session={sid}"):
        with client.websocket_connect(f"/v1/teleop?delay_s=0.05&display=false{query}") as ws:
            for k, v in enumerate(values):
                ws.send_json({"type": "teleop", "seq": k, "t": k / 30, "glove": v})
                got.setdefault(query, []).append(ws.receive_json()["qpos"])
    assert np.array(got[""]).tobytes() == np.array(got[f"&session={sid}"]).tobytes()
    assert np.ptp(np.array(got[""]), axis=0).max() > 0.05  # the robot moved
