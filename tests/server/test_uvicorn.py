"""Against a real uvicorn on a free 127.0.0.1 port: HTTP with httpx, the WebSocket with ``websockets``."""

from __future__ import annotations

import json
import socket
import threading
import time

import httpx
import pytest
import uvicorn
from websockets.exceptions import ConnectionClosedError, InvalidStatus
from websockets.sync.client import connect

from handretarget.server.app import create_app
from handretarget.server.settings import Settings

MAX_BODY = 64 * 1024


@pytest.fixture
def live(robots, factory, token, tmp_path):
    """(base address "127.0.0.1:PORT", token) of a server running in a thread; stopped afterwards."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    settings = Settings(port=port, token=token, preload=(), max_body_bytes=MAX_BODY, data_dir=tmp_path)
    app = create_app(settings, robots=robots, detector_factory=factory)
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", ws_max_size=MAX_BODY, lifespan="on"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    deadline = time.monotonic() + 20
    while not server.started:
        if time.monotonic() > deadline or not thread.is_alive():
            raise RuntimeError("uvicorn did not start")
        time.sleep(0.02)
    yield f"127.0.0.1:{port}", token
    server.should_exit = True
    thread.join(timeout=10)
    sock.close()
    assert not thread.is_alive()


def test_http_over_a_real_server(live, hand, hand_jpeg):
    address, token = live
    auth = {"authorization": f"Bearer {token}"}
    with httpx.Client(base_url=f"http://{address}", timeout=10) as http:
        assert http.get("/health").json()["status"] == "ok"
        assert http.get("/v1/robots").status_code == 401
        r = http.post("/v1/retarget", json={"keypoints": hand.tolist(), "seq": 1}, headers=auth)
        assert r.status_code == 200 and len(r.json()["qpos"]) == 16
        r = http.post("/v1/frames", content=hand_jpeg, headers={**auth, "content-type": "image/jpeg"})
        assert r.status_code == 200 and r.json()["hand"]["handedness"] == "right"
        as_json = {**auth, "content-type": "application/json"}
        big = http.post("/v1/retarget", content=b"[" * (MAX_BODY + 1), headers=as_json)
        assert big.status_code == 413 and big.json()["error"]["code"] == "payload_too_large"
        bad = http.post("/v1/retarget", content=b'{"keypoints": NaN}', headers=as_json)
        assert bad.status_code == 422


def test_websocket_over_a_real_server(live, hand, hand_jpeg):
    address, token = live
    with pytest.raises(InvalidStatus) as denied:
        connect(f"ws://{address}/v1/stream", open_timeout=10).close()
    assert denied.value.response.status_code == 401
    assert json.loads(denied.value.response.body)["error"]["code"] == "unauthorized"

    with connect(f"ws://{address}/v1/stream", additional_headers={"Authorization": f"Bearer {token}"}) as ws:
        ws.send(json.dumps({"type": "keypoints", "keypoints": hand.tolist(), "seq": 1, "t": 0.5}))
        result = json.loads(ws.recv(timeout=10))
        ws.send(hand_jpeg)
        frame = json.loads(ws.recv(timeout=10))
        ws.send("{bad")
        error = json.loads(ws.recv(timeout=10))
    assert result["type"] == "result" and result["seq"] == 1 and result["t"] == 0.5 and len(result["qpos"]) == 16
    assert frame["seq"] == 2 and frame["hand"] is not None  # the server's: one more than the previous message
    assert error["type"] == "error" and error["error"]["code"] == "bad_message"

    with connect(f"ws://{address}/v1/stream?token={token}") as ws:  # over uvicorn's ws_max_size: closed, 1009
        ws.send(b"\xff\xd8\xff" + bytes(MAX_BODY + 10))
        with pytest.raises(ConnectionClosedError) as closed:
            ws.recv(timeout=10)
    assert closed.value.rcvd.code == 1009


def test_exoskeleton_over_a_real_server(live):
    """Calibrate over HTTP, then stream exoskeleton frames over the WebSocket, on a real uvicorn."""

    from handretarget.human.exoskeleton.calibration import TRACKED
    from handretarget.human.exoskeleton.simulated import SimulatedOperator

    address, token = live
    operator = SimulatedOperator(5)
    arcs = {d: operator.sweep(d, 90.0, n=60).tolist() for d in TRACKED}
    with httpx.Client(base_url=f"http://{address}", timeout=10) as http:
        r = http.post("/v1/calibrations", json={"operator": "ada", "arcs": arcs},
                      headers={"authorization": f"Bearer {token}"})  # fmt: skip
    assert r.status_code == 201, r.text
    motion = operator.motion(3)
    frames = operator.frames(motion)
    with connect(f"ws://{address}/v1/exoskeleton?calibration={r.json()['id']}&token={token}") as ws:
        for i, frame in enumerate(frames):
            ws.send(json.dumps({"type": "exo", "poses": frame.tolist(), "seq": i}))
            reply = json.loads(ws.recv(timeout=10))
            assert reply["type"] == "human_joints" and reply["seq"] == i and len(reply["joint_angles"]) == 20
            assert all(reply["reachable"])
