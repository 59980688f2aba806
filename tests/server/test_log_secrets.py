"""The token never reaches a log line, and the recordings refuse whoever lacks it: a real server in a subprocess
(``handretarget serve --log-level debug``, so that even the handshake headers are logged), its stdout and
stderr captured, plus in-process checks of the subprotocol on every WebSocket and of the redaction itself."""

from __future__ import annotations

import http.client
import json
import logging
import os
import secrets
import sys
import time
from pathlib import Path

import httpx
import pytest
from starlette.testclient import WebSocketDenialResponse
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from handretarget.server.app import create_app
from handretarget.server.logs import REDACTED, SUBPROTOCOL, redact
from handretarget.server.settings import Settings
from tests.conftest import free_port, start_server, stop_server

REPO_ROOT = Path(__file__).resolve().parents[2]
SECRET = "s3cret-" + secrets.token_urlsafe(24)
WRONG = "wrong-" + secrets.token_urlsafe(16)
ID = "0123456789abcdef0123456789abcdef"  # well formed, never created


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    """(address "127.0.0.1:PORT", the log file holding the server's stdout and stderr, its data directory)."""
    tmp = tmp_path_factory.mktemp("served")
    port, data, log_path = free_port(), tmp / "data", tmp / "server.log"
    env = {k: v for k, v in os.environ.items() if not k.startswith("HANDRETARGET_")}
    env.update(HANDRETARGET_TOKEN=SECRET, HANDRETARGET_DATA_DIR=str(data), HANDRETARGET_PRELOAD="",
               PYTHONUNBUFFERED="1")  # fmt: skip
    command = [sys.executable, "-m", "handretarget.cli.main", "serve", "--port", str(port), "--log-level", "debug"]
    with open(log_path, "wb") as log:
        proc = start_server(command, log, env=env, cwd=REPO_ROOT, port=port)
    try:
        yield f"127.0.0.1:{port}", log_path, data
    finally:
        stop_server(proc)


def _log_once(log_path: Path, needle: str, count: int = 1) -> str:
    """The log, once it holds ``needle`` ``count`` times (lines are written after the answer is sent)."""
    deadline = time.monotonic() + 10
    while (text := log_path.read_text(errors="replace")).count(needle) < count and time.monotonic() < deadline:
        time.sleep(0.1)
    return text


def _keypoints(hand, seq: int) -> str:
    return json.dumps({"type": "keypoints", "keypoints": hand.tolist(), "seq": seq})


def test_connections_by_every_means_succeed_and_the_token_is_in_no_log_line(served, hand):
    address, log_path, _ = served
    auth = {"authorization": f"Bearer {SECRET}"}
    with httpx.Client(base_url=f"http://{address}", timeout=30) as http:
        assert http.get("/v1/robots", headers=auth).status_code == 200
        assert http.get("/v1/robots", params={"token": SECRET}).status_code == 401  # HTTP takes the header only
        session = http.post("/v1/sessions", json={}, headers=auth).json()["session"]
        r = http.post("/v1/recordings", json={"session": session, "task": "a"}, headers=auth)
        assert r.status_code == 201, r.text
        recording = r.json()["id"]

    means = [
        ({}, f"?session={session}&token={SECRET}"),
        ({"subprotocols": [SUBPROTOCOL, SECRET]}, f"?session={session}"),
        ({"additional_headers": auth}, f"?session={session}"),
    ]
    for seq, (kwargs, query) in enumerate(means, 1):
        with connect(f"ws://{address}/v1/stream{query}", open_timeout=30, **kwargs) as ws:
            ws.send(_keypoints(hand, seq))
            result = json.loads(ws.recv(timeout=120))  # the first loads the robot
            assert ws.subprotocol == (SUBPROTOCOL if "subprotocols" in kwargs else None)  # never the token
        assert result["type"] == "result" and result["seq"] == seq, result

    refused = [
        ({}, ""), ({}, f"?token={WRONG}"), ({"subprotocols": [SUBPROTOCOL, WRONG]}, ""),
        ({"subprotocols": [SECRET, SUBPROTOCOL]}, ""),  # the token goes after the marker, not before
        ({"additional_headers": {"authorization": f"Bearer {WRONG}"}}, ""),
    ]  # fmt: skip
    for kwargs, query in refused:
        with pytest.raises(InvalidStatus) as denied:
            connect(f"ws://{address}/v1/stream{query}", open_timeout=30, **kwargs).close()
        assert denied.value.response.status_code == 401, (kwargs, query)

    with httpx.Client(base_url=f"http://{address}", timeout=30) as http:
        got = http.get(f"/v1/recordings/{recording}", headers=auth).json()
    assert got["frames"] == 3  # each means streamed one frame on the recorded session

    text = _log_once(log_path, '"WebSocket /v1/stream', count=len(means) + len(refused))
    assert text.count("[accepted]") == len(means), text[-3000:]
    assert f"token={REDACTED}" in text  # the lines that carried it are there, redacted
    assert f"{SUBPROTOCOL}, {REDACTED}" in text  # the handshake's headers, logged at debug level
    assert f"Bearer {REDACTED}" in text
    assert SECRET not in text and WRONG not in text


def test_recordings_refuse_a_missing_or_wrong_token_over_a_real_server(served):
    address, log_path, _ = served
    paths = create_app(Settings(preload=())).openapi()["paths"]
    routes = sorted((m.upper(), p) for p, ops in paths.items() if p.startswith("/v1/recordings") for m in ops)
    assert len(routes) == 7, routes
    with httpx.Client(base_url=f"http://{address}", timeout=30) as http:
        for method, path in routes:
            url = path.replace("{recording_id}", ID).replace("{index}", "0")
            body = {"/v1/recordings": {"json": {"session": "s"}}, "/v1/recordings/{recording_id}/episodes": {
                "json": {"task": "a"}}}.get(path, {}) if method == "POST" else {}  # fmt: skip
            for auth in ({}, {"headers": {"authorization": f"Bearer {WRONG}"}}, {"params": {"token": SECRET}},
                         {"headers": {"authorization": f"Basic {SECRET}"}}):  # fmt: skip
                r = http.request(method, url, **auth, **body)
                assert r.status_code == 401 and r.json()["error"]["code"] == "unauthorized", (method, url, auth)
            r = http.request(method, url, headers={"authorization": f"Bearer {SECRET}"}, **body)
            assert r.status_code in (200, 404), (method, url, r.text)  # 404: no such recording or session
    assert SECRET not in _log_once(log_path, f"/v1/recordings?token={REDACTED}")


@pytest.mark.parametrize("bad", ["../x", "%2e%2e%2fx", "%2E%2E", "..%5cx", "%2Fetc%2Fpasswd", "/etc/passwd", "x"])
def test_recording_ids_that_leave_the_store_are_refused_by_every_route(served, bad):
    """Sent byte for byte (an HTTP client would resolve ``..`` itself); the directory ``../x`` names stays."""
    address, _, data = served
    sentinel = data / "x" / "recording.sqlite"
    sentinel.parent.mkdir(parents=True, exist_ok=True)
    sentinel.write_bytes(b"not to be touched")
    calls = [("GET", "", None), ("DELETE", "", None), ("POST", "/stop", None),
             ("POST", "/episodes", {"task": "a"}), ("POST", "/episodes/0/stop", None)]  # fmt: skip
    for method, tail, body in calls:
        conn = http.client.HTTPConnection(address, timeout=30)
        headers = {"authorization": f"Bearer {SECRET}", "content-type": "application/json"}
        conn.request(method, f"/v1/recordings/{bad}{tail}", body=None if body is None else json.dumps(body),
                     headers=headers)  # fmt: skip
        r = conn.getresponse()
        answer = json.loads(r.read())
        conn.close()
        assert r.status in (404, 422) and answer["error"]["code"] in ("validation_error", "not_found"), (method, tail)
    assert sentinel.read_bytes() == b"not to be touched"


@pytest.mark.parametrize("url", ["/v1/stream", "/v1/teleop", "/v1/exoskeleton"])
def test_every_websocket_takes_the_token_as_a_subprotocol_and_echoes_only_the_marker(make_client, token, url):
    client = make_client(host="0.0.0.0", token=token)
    with client.websocket_connect(url, subprotocols=[SUBPROTOCOL, token]) as ws:
        assert ws.accepted_subprotocol == SUBPROTOCOL
    for offer in ([SUBPROTOCOL, "wrong-token-0123456789"], [SUBPROTOCOL], ["other", token]):
        with pytest.raises(WebSocketDenialResponse) as denied, client.websocket_connect(url, subprotocols=offer):
            pass
        assert denied.value.status_code == 401, offer


def test_without_a_token_the_marker_is_still_echoed(client):
    """A browser fails a handshake that offered subprotocols and got none back, token or not."""
    with client.websocket_connect("/v1/stream", subprotocols=[SUBPROTOCOL, "anything"]) as ws:
        assert ws.accepted_subprotocol == SUBPROTOCOL
    with client.websocket_connect("/v1/stream") as ws:
        assert ws.accepted_subprotocol is None


def test_redact_removes_token_values_and_keeps_the_rest():
    create_app(Settings(token=SECRET, preload=()))  # registers the secret
    cases = {
        f'1.2.3.4:5 - "WebSocket /v1/stream?session=ab&token={WRONG}&robot=x" [accepted]':
            f'1.2.3.4:5 - "WebSocket /v1/stream?session=ab&token={REDACTED}&robot=x" [accepted]',
        f"< authorization: Bearer {WRONG}": f"< authorization: Bearer {REDACTED}",
        f"< sec-websocket-protocol: {SUBPROTOCOL}, {WRONG}": f"< sec-websocket-protocol: {SUBPROTOCOL}, {REDACTED}",
        f"bad token {SECRET} in a message": f"bad token {REDACTED} in a message",
        "send 'Authorization: Bearer <token>'": "send 'Authorization: Bearer <token>'",
        "GET /v1/robots?robot=allegro_right": "GET /v1/robots?robot=allegro_right",
    }  # fmt: skip
    for line, clean in cases.items():
        assert redact(line) == clean


def test_our_own_log_records_and_their_exceptions_are_cleaned(caplog):
    create_app(Settings(token=SECRET, preload=()))
    log = logging.getLogger("handretarget.server.test_log_secrets")
    with caplog.at_level(logging.INFO, logger=log.name):
        log.info("connected %s as %r", f"/v1/teleop?token={WRONG}", SECRET)
        try:
            raise ValueError(f"token {SECRET} rejected")
        except ValueError as exc:
            log.error("unhandled error", exc_info=exc)
    assert "connected /v1/teleop?token=[redacted] as '[redacted]'" in caplog.text
    assert "ValueError: token [redacted] rejected" in caplog.text
    assert SECRET not in caplog.text and WRONG not in caplog.text
